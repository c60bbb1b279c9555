"""Print the resolved configuration (defaults plus --config) as YAML; a bad --config file fails naming the key and what is allowed."""

from __future__ import annotations

import yaml

from hpt4m.config import to_dict

from .common import config_from_args

HELP = "print the resolved configuration"


def add_arguments(p) -> None:
    pass


def run(args) -> int:
    print(yaml.safe_dump(to_dict(config_from_args(args)), sort_keys=False), end="")
    return 0
