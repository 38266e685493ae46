"""Problem-file text shared by the scenario and CLI tests (a small double integrator)."""

from __future__ import annotations

#: [system] .. [cost] of the tiny double integrator (dt = 0.5, box sets, x0 = (1.5, 0))
DOUBLE_INTEGRATOR = """\
[system]
A = [[1.0, 0.5], [0.0, 1.0]]
B = [[0.125], [0.5]]

[sets]
state = { box = { lower = [-5.0, -2.0], upper = [5.0, 2.0] } }
input = { box = { lower = [-1.0], upper = [1.0] } }
disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }
terminal = { box = { lower = [-1.0, -1.0], upper = [1.0, 1.0] } }

[initial]
x0 = [1.5, 0.0]

[cost]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[0.1]]

"""


def tiny_problem(name: str, horizon: int, tail: str) -> str:
    """The tiny problem file with a name, a horizon and extra tables appended."""
    return (f'name = "{name}"\ndescription = "double integrator, box sets, N = {horizon}"\n\n'
            f"[problem]\nhorizon = {horizon}\n\n" + DOUBLE_INTEGRATOR + tail)


#: a 3-state chain (n_u = 2, octahedral W, N = 3): the exact tube takes well under a second
CHAIN3 = """\
name = "chain3"
description = "three-state chain, two inputs, octahedral disturbance, N = 3"

[problem]
horizon = 3

[system]
A = [[1.0, 0.2, 0.0], [0.0, 1.0, 0.2], [0.0, 0.0, 0.9]]
B = [[0.0, 0.02], [0.0, 0.2], [0.2, 0.0]]

[sets]
state = { box = { lower = [-1.0, -1.0, -1.0], upper = [1.0, 1.0, 1.0] } }
input = { box = { lower = [-1.0, -1.0], upper = [1.0, 1.0] } }
disturbance = { vertices = [[0.01, 0.0, 0.0], [-0.01, 0.0, 0.0], [0.0, 0.01, 0.0],
                            [0.0, -0.01, 0.0], [0.0, 0.0, 0.01], [0.0, 0.0, -0.01]] }
terminal = { box = { lower = [-0.6, -0.6, -0.6], upper = [0.6, 0.6, 0.6] } }

[initial]
x0 = [0.5, 0.1, 0.0]

[cost]
Q = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
R = [[0.1, 0.0], [0.0, 0.1]]

[simulation]
runs = 2
seed = 0
disturbance = "uniform"
stop = "horizon"
"""
