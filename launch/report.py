#!/usr/bin/env python3
"""launch/report.py RUN_DIR [--follow SECONDS] | --novelties OUT_DIR RUN_DIR...: the
report of a single-life run (`launch/mtq report`); what it makes: mtqlib/report."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    from mtqlib.report import main  # noqa: E402
except ImportError as e:  # a python3 without Debian's python3-matplotlib or python3-markdown
    sys.exit("report: %s: run it with /usr/bin/python3 (launch/setup.sh installs python3-matplotlib "
             "and python3-markdown)" % e)

if __name__ == "__main__":
    main()
