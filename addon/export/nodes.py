"""Reading the emitter node trees of worlds and lamps: the active output, what feeds a socket,
default values. (Material graphs compile to programs: see addon/export/shading.)

Emitters are constant: a linked input is reported and replaced by the socket's own value.
"""
from .shading.graph import active_output, source

__all__ = ["active_output", "source_of", "value", "warn_linked_inputs"]


def source_of(socket):
    """The (node, output socket) that feeds `socket`, or None if nothing does."""
    src = source(socket)
    return None if src.node is None else (src.node, src.output)


def value(socket):
    """The socket's own constant: a float, or an RGB tuple for colours."""
    v = socket.default_value
    if socket.type == 'RGBA':
        return tuple(float(c) for c in v[:3])
    if socket.type == 'VECTOR':
        return tuple(float(c) for c in v)
    return float(v)


def warn_linked_inputs(node, owner, log):
    """Report every non-shader input of `node` that another node drives; its default is used."""
    for socket in node.inputs:
        if socket.type == 'SHADER' or not socket.enabled:
            continue
        source = source_of(socket)
        if source is not None:
            log.add(f"{owner}: input '{socket.name}' of node '{node.name}' is linked to "
                    f"'{source[0].name}' ({source[0].bl_label}), which is not supported; "
                    f"used the socket's default value")
