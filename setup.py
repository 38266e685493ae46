"""Build hook for the optional compiled kernel (everything else is in pyproject.toml).

``selftrig.sets._vkernel`` holds the compiled kernels of ``selftrig.sets`` (3-D vertex
enumeration, 3-D sums, the radial certificate, basic solutions, the 2-D sweep, the
constructor's row normalisation; issue #16), each behind its numpy reference. It is optional: without a C compiler the install still succeeds
and the numpy routes are used (``selftrig.sets._lines3.HAVE_KERNEL`` says which).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "selftrig.sets._vkernel",
            ["src/selftrig/sets/_vkernel.c"],
            # no fused multiply-add: the kernels' error bounds count one rounding per
            # operation, and unit_rows must give numpy's bits (tests/sets)
            extra_compile_args=["-O3", "-std=c99", "-ffp-contract=off"],
            optional=True,
        )
    ]
)
