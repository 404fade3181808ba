"""Walking a material's node graph as Cycles evaluates it, with node groups flattened.

A place in the flattened graph is (node, context): the context is the tuple of group nodes
entered to reach the node's tree, outermost first. Reroutes, muted nodes, group inputs and
group outputs are transparent: source() follows them to the node that computes a value, or
to the socket whose typed-in value is used.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Source:
    """What feeds an input: a node's output in a context, or a socket's own default."""
    node: object = None
    output: object = None
    context: tuple = ()
    default: object = None      # the socket whose default_value is the value (node is None)


def _group_output(tree):
    outputs = [n for n in tree.nodes if n.type == 'GROUP_OUTPUT']
    active = [n for n in outputs if n.is_active_output]
    return (active or outputs or [None])[0]


def _socket_by_identifier(sockets, identifier):
    for s in sockets:
        if s.identifier == identifier:
            return s
    return None


def source(socket, context=()) -> Source:
    """The Source of an input socket of a node in `context`."""
    while True:
        links = [link for link in socket.links if link.is_valid and not link.is_muted]
        if not links:
            return Source(default=socket, context=context)
        node, out = links[0].from_node, links[0].from_socket
        if node.type == 'REROUTE':
            socket = node.inputs[0]
        elif node.mute:
            # A muted node forwards the input its internal link ties to this output.
            through = [link.from_socket for link in node.internal_links if link.to_socket == out]
            if not through:
                return Source(default=out, context=context)
            socket = through[0]
        elif node.type == 'GROUP_INPUT':
            if not context:
                return Source(default=out, context=context)
            group_node = context[-1]
            outer = _socket_by_identifier(group_node.inputs, out.identifier)
            if outer is None:
                return Source(default=out, context=context)
            socket, context = outer, context[:-1]
        elif node.type == 'GROUP':
            tree = node.node_tree
            inner_out = _group_output(tree) if tree is not None else None
            inner = (_socket_by_identifier(inner_out.inputs, out.identifier)
                     if inner_out is not None else None)
            if inner is None:
                return Source(default=out, context=context)
            socket, context = inner, context + (node,)
        else:
            return Source(node=node, output=out, context=context)


def active_output(node_tree):
    """The output node Cycles renders from (target ALL or CYCLES), or None."""
    if node_tree is None:
        return None
    return node_tree.get_output_node('CYCLES')


def where(node, context) -> str:
    """A node's name for warnings, with the groups it sits in."""
    path = "/".join(g.name for g in context)
    return f"'{path}/{node.name}'" if path else f"'{node.name}'"
