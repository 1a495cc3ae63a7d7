import os
import sys

from .cli import main

try:
    sys.exit(main())
except BrokenPipeError:
    # the reader went away (e.g. `list cfg | head`): no traceback; stdout to
    # /dev/null so that the interpreter's final flush does not raise again
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    sys.exit(1)
