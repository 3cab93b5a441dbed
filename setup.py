"""Which packages the wheel holds, found rather than listed: everything under cablesim/,
and generated/ (committed build products at the top of the repository, beside derive/ and
templates/) installed as the subpackage cablesim.generated, so a wheel never puts a bare
top-level module named `generated` into site-packages. The rest is in pyproject.toml."""

from setuptools import find_namespace_packages, setup

setup(
    packages=[*find_namespace_packages(include=["cablesim", "cablesim.*"], exclude=["*.__pycache__"]),
              "cablesim.generated",
              *(f"cablesim.generated.{p}" for p in find_namespace_packages(where="generated",
                                                                            exclude=["*__pycache__*"]))],
    package_dir={"cablesim": "cablesim", "cablesim.generated": "generated"},
)
