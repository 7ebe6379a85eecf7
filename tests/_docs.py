"""JSON-like documents in the tests that mutate them: one definition of where a mutation can land."""


def spots(doc):
    """Every (container, key) of a JSON-like document."""
    out = []
    stack = [doc]
    while stack:
        d = stack.pop()
        items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
        for k, v in items:
            out.append((d, k))
            stack.append(v)
    return out
