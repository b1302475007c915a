"""An example third-party adaptix plugin (see docs/plugins.md)."""
