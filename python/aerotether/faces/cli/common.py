"""Names the command-line modules share (the program name in messages)."""

PROG = "aerotether"
