"""Type stub of the compiled kernel ``_vkernel.c`` (built by setup.py, optional)."""

def lines3(A: object, b: object, tol_abs: float, out: object, /) -> int:
    """Vertex count (>= 4) written into ``out``, or a negative decline code."""

def sum3(A1: object, V1: object, A2: object, V2: object, G: object, g: object, W: object, /
         ) -> tuple[int, int]:
    """(rows, vertices) of the 3-D Minkowski sum written into G, g, W, or (code < 0, 0)."""

def radial(V: object, A: object, b: object, n: int, tol_abs: float, /) -> bool:
    """Whether the radial certificate proves the vertex list V complete for A x <= b."""

def basic(A: object, b: object, n: int, out: object, /) -> int:
    """Merged feasible basic solutions of every n-row subsystem written into out, or < 0."""

def walk(A: object, b: object, x0: object, c: object, out: object, info: object, /) -> int:
    """Vertices of the edge walk written into out (info[0] = 1: proven), or < 0."""

def pulled(V: object, A: object, b: object, n: int, tol_abs: float, /) -> bool:
    """Whether the radial proof on a pulling triangulation proves V the vertex set."""

def polygon(A: object, b: object, V: object, order: object, /) -> int:
    """m when every row of the 2-D set is a proven edge (V and order written), else -1."""

def unit_rows(A: object, b: object, n: int, zero: float, /) -> bool:
    """Whether every row is finite and non-zero; then A and b are scaled in place."""
