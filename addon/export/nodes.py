"""Reading Blender node trees as constants: the active output, what feeds a socket, default values.

Tempera has no texture system yet, so every input is a constant: a linked input is reported
and replaced by the value typed into the socket.
"""


def active_output(node_tree):
    """The output node Cycles renders from (target ALL or CYCLES), or None."""
    if node_tree is None:
        return None
    return node_tree.get_output_node('CYCLES')


def source_of(socket):
    """The (node, output socket) that feeds `socket`, or None if nothing does.

    Reroutes and muted nodes are transparent in Blender's evaluation, so they are here too.
    """
    while True:
        links = [link for link in socket.links if link.is_valid and not link.is_muted]
        if not links:
            return None
        node, out = links[0].from_node, links[0].from_socket
        if node.type == 'REROUTE':
            socket = node.inputs[0]
        elif node.mute:
            # A muted node forwards the input its internal link ties to this output.
            through = [link.from_socket for link in node.internal_links if link.to_socket == out]
            if not through:
                return None
            socket = through[0]
        else:
            return node, out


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
