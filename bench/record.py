"""A bench's report as JSON with where its numbers came from (clearstereo.provenance): the code, libraries,
machine and the data sets it read."""

from __future__ import annotations

import json

try:
    from clearstereo.provenance import code_state

    STARTED_WITH = code_state()  # the code as the bench began: what ran, whatever the tree holds when it ends
except ImportError:  # an older checkout measured through PYTHONPATH, from before results kept a record
    STARTED_WITH = None


def dumps(report: dict, data: dict | None = None) -> str:
    try:
        from clearstereo.provenance import provenance
    except ImportError:  # an older checkout measured through PYTHONPATH, from before results kept a record
        import clearstereo

        prov = {"code": {"clearstereo": clearstereo.__version__, "commit": None, "dirty": None, "recorded": False}}
    else:
        prov = provenance(data, code=STARTED_WITH)
    return json.dumps({**report, "provenance": prov}, indent=1)
