"""Build the optional C kernel of :func:`afcsynth.hinf_norm` (issue 18 item 6).

Everything else is declared in pyproject.toml. ``afcsynth._hinf_small`` uses only the
CPython C API and the buffer protocol, and takes LAPACK from SciPy's
``scipy.linalg.cython_lapack`` capsules at import time, so it links against nothing but
Python. ``optional=True``: without a C compiler the install still succeeds and
``hinf_norm`` runs its Python path (``afcsynth.norms.COMPILED`` is then False).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "afcsynth._hinf_small",
            [
                "afcsynth/_hinf_small.c",
                "afcsynth/_hinf_form.c",
                "afcsynth/_hinf_response.c",
                "afcsynth/_hinf_level.c",
            ],
            depends=["afcsynth/_hinf_small.h"],
            extra_compile_args=["-O2", "-std=c99", "-fvisibility=hidden"],
            optional=True,
        )
    ]
)
