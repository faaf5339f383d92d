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
        code = ('import sys; sys.path.insert(0, "tests"); import harness; '
                'print(",".join(str(harness.DomainLease().domain_id) for _ in range(99)))')
        out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                             cwd=harness.ROOT, timeout=60, check=True).stdout
        assert str(held.domain_id) not in out.strip().split(',')
    finally:
        held.release()
