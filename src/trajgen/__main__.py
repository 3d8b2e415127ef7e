"""`python -m trajgen`: the `trajgen` command."""

from trajgen.cli import main

if __name__ == "__main__":
    main()
