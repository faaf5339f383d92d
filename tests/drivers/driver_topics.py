"""What the node tests say to a driver node and read back from it over topics: PtzCommand
messages, and the driver's own values on /diagnostics."""
from diagnostic_msgs.msg import DiagnosticArray
from ptz_interfaces.msg import PtzCommand


def cmd(mode, **fields) -> PtzCommand:
    """A PtzCommand of ``mode`` with ``fields`` set (header stamp 0: unknown)."""
    msg = PtzCommand()
    msg.mode = mode
    for k, v in fields.items():
        setattr(msg, k, v)
    return msg


def diagnostic_value(arr: DiagnosticArray, key: str):
    """The first value named ``key`` in any status of ``arr``, or None."""
    return next((kv.value for st in arr.status for kv in st.values if kv.key == key), None)


def last_refused(ros, predicate, timeout=5.0) -> str:
    """The driver's ``last_refused`` diagnostic (why its last command was refused) once it
    satisfies ``predicate``; AssertionError on timeout."""
    arr = ros.wait_for_message(DiagnosticArray, '/diagnostics', timeout, predicate=lambda a: (
        diagnostic_value(a, 'last_refused') is not None and predicate(diagnostic_value(a, 'last_refused'))))
    return diagnostic_value(arr, 'last_refused')
