"""`python -m trajgen`: the `trajgen` command."""

from trajgen.cli import main

main()
