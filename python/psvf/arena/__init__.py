"""The shared-control arena: every assistance law on the same simulated users and scenes (docs/arena.md)."""
