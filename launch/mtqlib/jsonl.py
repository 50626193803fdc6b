"""The run folder's JSON-lines files (results, metrics)."""
import json


def rows(path):
    """The rows of a JSON-lines file, in order, without the lines that do not
    parse (a row a kill cut short, an empty line)."""
    with open(path) as f:
        for line in f:
            try:
                yield json.loads(line)
            except json.JSONDecodeError:
                continue  # a row a kill cut short
