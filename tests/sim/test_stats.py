"""The simulator is not easy by construction (acceptance): on the base suite at episode start
fewer than 10 % of the targets in view already score >= 0.9, and the mean initial confidence of
detected targets is 0.5-0.8. Same computation as `python scripts/sim_stats.py --suite base`."""
import importlib.util

from harness import ROOT


def test_base_suite_start_is_not_easy():
    spec = importlib.util.spec_from_file_location('sim_stats', ROOT / 'scripts' / 'sim_stats.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    s = mod.stats('base', 0, budget=None)      # the start only: no ceiling_motion search
    assert s['scenarios'] == 150 and s['targets_in_view'] >= 400
    assert s['fraction_in_view_already_ge_0.9'] < 0.10
    assert 0.5 <= s['mean_initial_confidence_detected'] <= 0.8
    assert s['ceiling']['fraction'] == 1.0 and s['ceiling_motion'] is None
