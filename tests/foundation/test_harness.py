"""The harness's domain leases keep concurrent test runs apart."""
import subprocess
import sys

import harness


def test_leases_held_at_once_never_share_a_domain():
    leases = [harness.DomainLease() for _ in range(20)]
    try:
        ids = [lease.domain_id for lease in leases]
        assert len(set(ids)) == len(ids)
        assert all(1 <= i <= 100 for i in ids)
    finally:
        for lease in leases:
            lease.release()


def test_a_lease_held_by_another_process_is_skipped():
    held = harness.DomainLease()
    try:
        # The other process takes every id it can get (other test runs may hold some too).
        code = ('import sys; sys.path.insert(0, "tests"); import harness\n'
                'ids = []\n'
                'try:\n'
                '    while True: ids.append(harness.DomainLease(attempts=100).domain_id)\n'
                'except RuntimeError: pass\n'
                'print(",".join(map(str, ids)))')
        out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                             cwd=harness.ROOT, timeout=60, check=True).stdout
        ids = [int(i) for i in out.strip().split(',') if i]
        assert ids and len(set(ids)) == len(ids)
        assert held.domain_id not in ids
    finally:
        held.release()
