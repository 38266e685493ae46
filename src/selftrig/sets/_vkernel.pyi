"""Type stub of the compiled kernel ``_vkernel.c`` (built by setup.py, optional)."""

def lines3(A: object, b: object, tol_abs: float, out: object, /) -> int:
    """Vertex count (>= 4) written into ``out``, or a negative decline code."""
