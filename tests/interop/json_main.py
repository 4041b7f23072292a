"""The contract every checker keeps: print exactly one JSON object on stdout, also when it fails
(then `{"error": ..., "traceback": ...}` and exit status 1), so the Rust side always parses."""

import json
import sys
import traceback


def run(main):
    try:
        main()
    except BaseException as e:  # noqa: BLE001 - the contract is one JSON object, whatever went wrong
        if isinstance(e, SystemExit) and e.code in (0, None):
            raise
        print(json.dumps({"error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}))
        sys.exit(1)
