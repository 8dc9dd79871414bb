"""Package layout only; everything else is in pyproject.toml.

The training and evaluation tools live in the repository's ``agents/`` folder (read and run
from the root as ``python -m agents.train``) and install as ``gtm_gym_agents``, so the wheel
has no top-level package named ``agents`` that could clash with another distribution.
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["gtm_gym", "gtm_gym.*"]), "gtm_gym_agents"],
    package_dir={"gtm_gym_agents": "agents"},
)
