"""Build hook for the optional compiled kernel (everything else is in pyproject.toml).

``selftrig.sets._vkernel`` is the C kernel of ``selftrig.sets._lines3`` (3-D vertex
enumeration, issue #16). It is optional: without a C compiler the install still succeeds
and the numpy routes are used (``selftrig.sets._lines3.HAVE_KERNEL`` says which).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "selftrig.sets._vkernel",
            ["src/selftrig/sets/_vkernel.c"],
            extra_compile_args=["-O3", "-std=c99"],
            optional=True,
        )
    ]
)
