"""Adapters: turn costs into the next parameter values (ask/tell)."""
