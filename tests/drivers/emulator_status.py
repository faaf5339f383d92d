"""Reading the JSON status file that pelco_emulator and onvif_emulator keep up to date."""
import json
import time
from pathlib import Path


def read_status(path):
    """The emulator's latest status, or None while the file is missing or half-written."""
    try:
        return json.loads(Path(path).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def wait_status(path, pred, timeout):
    """The first status satisfying ``pred`` within ``timeout`` s; AssertionError otherwise."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        st = read_status(path)
        if st is not None and pred(st):
            return st
        time.sleep(0.01)
    raise AssertionError(f'emulator status never matched; last: {read_status(path)}')
