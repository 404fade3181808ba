"""WarningLog: the exporter's warnings without repeats, those that change the image first."""


class WarningLog:
    def __init__(self):
        self._changing, self._harmless = [], []
        self._seen = set()

    def add(self, message: str, harmless: bool = False) -> None:
        """`harmless`: what is used instead renders the same image (a note, listed last)."""
        # The same material or node can be reached many times (instances, shared node
        # groups); the user needs to read each problem once.
        if message not in self._seen:
            self._seen.add(message)
            (self._harmless if harmless else self._changing).append(message)

    @property
    def messages(self) -> list:
        return self._changing + self._harmless
