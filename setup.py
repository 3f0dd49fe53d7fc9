"""What pyproject.toml cannot say (or says only experimentally): the packages and the C extension.

Everything else is in pyproject.toml.

- The packages are found as ``[tool.setuptools.packages.find]`` would (``w2m_core``, ``storage``,
  ``flows``, their subpackages and the data folders under them), and the repository's top-level
  ``migrations/`` folder (Alembic) ships inside the package as ``storage.migrations``: an installed
  walk2map finds its migrations through ``importlib.resources`` (``storage/migrate.py``), from a wheel
  as from an editable install.
- The compiled fast path of the Android log reader is optional: where it cannot be built, the
  vectorised numpy/Arrow reader reads every file (the same results, about 3x slower).
"""

from setuptools import Extension, find_namespace_packages, setup

setup(
    packages=[
        *find_namespace_packages(
            include=["w2m_core", "w2m_core.*", "storage", "storage.*", "flows", "flows.*"]
        ),
        "storage.migrations",
        "storage.migrations.versions",
    ],
    package_dir={"storage.migrations": "migrations"},
    ext_modules=[
        Extension(
            "w2m_core.recordings._android_scan",
            sources=["w2m_core/recordings/_android_scan.c"],
            extra_compile_args=["-O2", "-fno-fast-math", "-ffp-contract=off"],
            optional=True,
        )
    ],
)
