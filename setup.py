"""The package layout (the rest of the metadata is in pyproject.toml).

The top level of the repository is given: hpt4m/ (the engine), app/ (the CLI and workbench), configs/ and
static/ (shipped files). Installed, app/ is the package hpt4m_app, so that the wheel puts no generic name such as
`app` on sys.path, and configs/ and static/ are the package data hpt4m.configs and hpt4m.static, read through
importlib (hpt4m.resources), from the checkout and from a wheel alike.
"""

from setuptools import find_packages, setup

APP_NAME = "hpt4m_app"
DATA = {"hpt4m.configs": "configs", "hpt4m.static": "static"}

packages = find_packages(include=["hpt4m", "hpt4m.*"])
packages += [APP_NAME + name[len("app"):] for name in find_packages(include=["app", "app.*"])]
packages += list(DATA)

setup(
    packages=packages,
    package_dir={APP_NAME: "app", **DATA},
    package_data={name: ["**/*"] for name in DATA},
    include_package_data=False,
)
