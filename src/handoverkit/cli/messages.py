"""`fail` is handoverkit/messages.py (bench's offline experiments print the same one-line error and
may not import cli); the subcommands import it by this name."""
from handoverkit.messages import fail

__all__ = ["fail"]
