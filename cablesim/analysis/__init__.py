"""Computations over a robot and a path: workspaces, margins (no figures, no files)."""
