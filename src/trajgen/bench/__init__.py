"""Experiments: tasks x trials x variants, run in parallel and resumably, stored in SQLite."""
