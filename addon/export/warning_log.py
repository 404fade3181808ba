"""WarningLog: the exporter's warnings, in the order they were first raised, without repeats."""


class WarningLog:
    def __init__(self):
        self.messages = []
        self._seen = set()

    def add(self, message: str) -> None:
        # The same material or node can be reached many times (instances, shared node
        # groups); the user needs to read each problem once.
        if message not in self._seen:
            self._seen.add(message)
            self.messages.append(message)
