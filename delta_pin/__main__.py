"""``python -m delta_pin`` runs the command line."""

from .cli import run

run()
