"""Tests of beltvib.studies.maps: a 2 x 2 map against direct calls of the three solvers (and of the harmonic balance at
the refined level: the reference's change), the resolved-flag rule, Dask (2 workers) against serial (the same
CSV bytes), and the validation of the grid."""
import io

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.solvers import harmonic_balance
from beltvib.studies import maps
from beltvib.theory import multimode
from beltvib.numerics import readout
from beltvib.theory.response import response
from bookrun import kernel

SPAN = (0.18, 0.34)
KW = dict(gamma_span=SPAN, hb_modes=4, hb_harmonics=3, mm_order=1, n_gamma=201, hb_refine=(2, 2), hb_extra=0)
FINE = (6, 5)                         # (hb_modes, hb_harmonics) + hb_refine: the reference (hb_extra = 0)


def _map(scheduler="local", n_workers=None, **settings):
    """validity_map with its settings as keywords (the settings checked first, then where it runs)."""
    return maps.validity_map(maps.MapSettings(**settings), scheduler=scheduler, n_workers=n_workers)


@pytest.fixture(scope="module")
def small_map():
    return maps.validity_map(maps.MapSettings([400.0, 800.0], [25.0, 50.0], [1.0], **KW), scheduler="serial")


def _folds_by_amplitude(curve):
    """(upper, lower): the primary fold pair (beltvib.numerics.readout), in the order of the old rule's two largest folds."""
    pair = readout.fold_pair(curve)
    return np.array([pair.upper, pair.lower])


def test_map_of_a_2x2_grid_against_direct_calls(small_map):
    m = small_map
    assert len(m.columns["method"]) == 4 * len(maps.METHODS)
    for i, Ee in enumerate(m.Ee):
        for j, Ev in enumerate(m.Ev):
            p = BeltParameters(Ee=Ee, Ev=Ev, e1=BeltParameters.E1_PAPER)
            hb = harmonic_balance.continuation(p, SPAN, n_modes=4, harmonics=3)
            fine = harmonic_balance.continuation(p, SPAN, n_modes=FINE[0], harmonics=FINE[1])
            mm = multimode.continuation(p, SPAN, k=1, M=1, n_gamma=maps.MM_N_GAMMA, n_seeds=maps.MM_N_SEEDS)
            # the multi-mode row: that curve's read-out; the hb row: the finer level (the reference), computed
            # near the coarse level's features there, against the whole-span curve at that level
            for method, curve, tol in (("hb", fine, 1e-6), ("ms-multi", mm, 1e-9)):
                up, low = m.select(method, "fold_upper")[i, j, 0], m.select(method, "fold_lower")[i, j, 0]
                f = _folds_by_amplitude(curve)
                assert up == pytest.approx(f[0], abs=tol) and low == pytest.approx(f[1], abs=tol)
                peak = m.select(method, "peak")[i, j, 0]
                top = float(np.max(curve.midspan_amplitude))
                assert top <= peak * (1 + 1e-5) and peak <= top * (1 + 1e-3)
            assert (m.select("hb", "n_modes")[i, j, 0], m.select("hb", "harmonics")[i, j, 0]) == FINE
            # single mode: the number of roots of (44) changes across each fold speed
            for col in ("fold_upper", "fold_lower"):
                g = m.select("ms-single", col)[i, j, 0]
                n = response(p, [g - 1e-9, g + 1e-9]).n_roots
                assert sorted(n) == [1, 3]
            up = m.select("ms-single", "fold_upper")[i, j, 0]
            r = response(p, [up - 1e-9]).amplitude[0]
            assert np.nanmax(r) > 0
            # errors are against the harmonic balance
            for method in maps.METHODS:
                pk = m.select(method, "peak")[i, j, 0]
                assert m.select(method, "peak_error")[i, j, 0] == pytest.approx(
                    pk / m.select("hb", "peak")[i, j, 0] - 1.0, abs=1e-12)
                assert m.select(method, "fold_lower_error")[i, j, 0] == pytest.approx(
                    m.select(method, "fold_lower")[i, j, 0] - m.select("hb", "fold_lower")[i, j, 0], abs=1e-12)
            # the reference's change: harmonic balance at the refined level, called directly
            f, g = _folds_by_amplitude(hb), _folds_by_amplitude(fine)
            ch = {q: m.select("hb", f"ref_change_{q}")[i, j, 0] for q in maps.QUANTITIES}
            assert ch["fold_upper"] == pytest.approx(abs(f[0] - g[0]), rel=1e-6, abs=1e-9)
            assert ch["fold_lower"] == pytest.approx(abs(f[1] - g[1]), rel=1e-6, abs=1e-9)
            a = maps.curve_summary(hb, SPAN)
            b = maps.curve_summary(fine, SPAN)
            assert ch["peak"] == pytest.approx(abs(b[0] / a[0] - 1.0), abs=1e-5)   # the local fine level: read-out
            assert ch["peak"] > 1e-6 and ch["fold_upper"] > 1e-7          # (4, 3) -> (6, 5) is a real change
            assert m.select("hb", "ref_meets_tol")[i, j, 0] == bool(max(ch.values()) < maps.REF_TOL)
            for method in maps.METHODS:                                  # the same columns on every row of a point
                for q in maps.QUANTITIES:
                    assert m.select(method, f"ref_change_{q}")[i, j, 0] == ch[q]
                    err = m.select(method, f"{q}_error")[i, j, 0]
                    assert m.select(method, f"{q}_resolved")[i, j, 0] == bool(abs(err) > maps.RESOLVE_FACTOR * ch[q])
                    if method == "hb":
                        assert not m.select(method, f"{q}_resolved")[i, j, 0]
    # more damping, lower peak (all three methods)
    for method in maps.METHODS:
        pk = m.select(method, "peak")
        assert np.all(pk[:, 1, 0] < pk[:, 0, 0])


def test_undamped_point_has_no_peak_but_a_lower_fold():
    rows = maps.point_summary(400.0, 0.0, 1.0, **KW)
    for r in rows:
        assert np.isnan(r["peak"]) and np.isnan(r["fold_upper"]) and np.isnan(r["peak_error"])
        assert SPAN[0] < r["fold_lower"] < SPAN[1]
        # missing at both levels: no change; a missing error is never resolved
        assert r["ref_change_peak"] == 0.0 and r["ref_change_fold_upper"] == 0.0
        assert not r["peak_resolved"] and not r["fold_upper_resolved"]
        assert 0.0 < r["ref_change_fold_lower"] < 1e-2


def test_resolved_rule():
    """Resolved: the error exceeds twice the reference's change (its distance to the converged limit where the
    changes halve per level); an error between one and two changes, resolved by the old rule, is not."""
    err = np.array([3e-4, -3e-4, 1.5e-4, 2e-4, 5e-5, np.nan, 3e-3, 3e-3, 0.0])
    chg = np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, np.inf, np.nan, 0.0])
    assert maps.RESOLVE_FACTOR == 2.0
    assert maps.resolved(err, chg).tolist() == [True, True, False, False, False, False, False, False, False]
    assert maps.resolved(err, chg, factor=1.0).tolist()[2] is True           # the old rule
    assert maps.resolved(1e-3, 0.0) and not maps.resolved(1e-5, 1e-4)
    with pytest.raises(ValueError, match="factor"):
        maps.resolved(1e-3, 1e-4, factor=0.5)


def test_dask_two_workers_and_the_serial_run_inside_a_build_give_the_same_bytes(monkeypatch):
    args = ([400.0], [25.0], [0.5, 1.0])
    monkeypatch.delenv(kernel.SCHEDULER_ENV, raising=False)
    serial, dask = io.StringIO(), io.StringIO()
    maps.validity_map(maps.MapSettings(*args, **KW), scheduler="local", n_workers=2).to_csv(dask)
    # inside a build (the runner sets BELTVIB_IN_BUILD) the notebook's default runs in this process: no cluster
    monkeypatch.setenv(kernel.BUILD_ENV, "1")

    def no_dask(*a, **k):
        raise AssertionError("a Dask cluster was used inside a build")

    monkeypatch.setattr(maps, "_on_dask", no_dask)
    maps.validity_map(maps.MapSettings(*args, **KW), scheduler=kernel.resolve_scheduler()).to_csv(serial)
    assert serial.getvalue() == dask.getvalue()
    assert serial.getvalue().count("\n") == 1 + 1 + 2 * len(maps.METHODS)


TINY = dict(gamma_span=SPAN, hb_modes=2, hb_harmonics=1, mm_order=0, n_gamma=11, hb_refine=(0, 2))


def test_a_map_sent_from_the_only_worker_thread_runs_serially_and_says_so(monkeypatch):
    """Issue #20: a map sent to a one-worker cluster from that worker's only thread waited for it forever; now it
    computes in that thread, with a warning.  A LocalCluster of one single-threaded worker, with a timeout."""
    import warnings

    from distributed import Client

    def task(address):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = io.StringIO()
            maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], **TINY), scheduler=address).to_csv(out)
        return out.getvalue(), [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]

    with maps.local_cluster(1) as cluster, Client(cluster) as client:    # one single-threaded worker process
        table, said = client.submit(task, cluster.scheduler_address, pure=False).result(timeout=120)
    serial = io.StringIO()
    maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], **TINY), scheduler="serial").to_csv(serial)
    assert table == serial.getvalue()
    assert len(said) == 1 and "runs serially" in said[0] and "no free worker thread" in said[0], said


@pytest.mark.parametrize("env,scheduler,expected", [
    ({}, None, "local"),
    ({"BELTVIB_SCHEDULER": "tcp://h:8786"}, None, "tcp://h:8786"),
    ({"BELTVIB_IN_BUILD": "1"}, None, "serial"),
    ({"BELTVIB_IN_BUILD": "1", "BELTVIB_SCHEDULER": "tcp://h:8786"}, None, "tcp://h:8786"),   # a cluster named
    ({"BELTVIB_IN_BUILD": "true", "BELTVIB_SCHEDULER": " "}, None, "serial"),
    ({"BELTVIB_IN_BUILD": "0"}, None, "local"),
    ({"BELTVIB_IN_BUILD": ""}, None, "local"),
    ({"BELTVIB_IN_BUILD": "1"}, "tcp://other:8786", "tcp://other:8786"),     # an explicit address scales out
    ({"BELTVIB_IN_BUILD": "1"}, "local", "local"),
    ({"BELTVIB_SCHEDULER": "tcp://h:8786"}, "serial", "serial"),
])
def test_resolve_scheduler(monkeypatch, env, scheduler, expected):
    """The rule of the book's notebook (bookrun.kernel), which passes its result to validity_map."""
    for name in (kernel.SCHEDULER_ENV, kernel.BUILD_ENV):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    assert kernel.resolve_scheduler(scheduler) == expected


@pytest.mark.parametrize("bad", [5, "", "  ", b"tcp://h:1"])
def test_resolve_scheduler_validates(bad):
    with pytest.raises(ValueError, match="scheduler"):
        kernel.resolve_scheduler(bad)
    with pytest.raises(ValueError, match="scheduler"):
        maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], **TINY), scheduler=bad)


def test_the_map_reads_no_environment(monkeypatch):
    """The runner's variables do not change where the map computes: only its arguments do."""
    seen = []

    def record(grid, kw, address, n_workers, own_worker=None):
        seen.append((address, own_worker))
        return None                                  # then computed serially

    monkeypatch.setattr(maps, "_on_dask", record)
    for name, value in ((kernel.BUILD_ENV, "1"), (kernel.SCHEDULER_ENV, "tcp://h:8786"),
                        (kernel.DASK_WORKER_ENV, "tcp://w:1")):
        monkeypatch.setenv(name, value)
    maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], **TINY))
    maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], **TINY), scheduler="tcp://x:1", own_worker="tcp://w:2")
    assert seen == [("local", None), ("tcp://x:1", "tcp://w:2")]


_NO_DASHBOARD_CHECK = r"""
import socket, urllib.error, urllib.request, warnings
from beltvib.studies import maps

hold = socket.socket()
try:                                  # hold the dashboard's default port (if nobody else does already)
    hold.bind(("127.0.0.1", 8787))
    hold.listen()
except OSError:
    pass
try:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cluster = maps.local_cluster(1)
    with cluster:
        http = cluster.scheduler.http_server
        bound = [sock.getsockname()[:2] for sock in http._sockets.values()]
        assert bound and all(host == "127.0.0.1" and port != 8787 for host, port in bound), bound
        port = bound[0][1]
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        assert opener.open(f"http://127.0.0.1:{port}/health", timeout=10).status == 200    # the server is up
        try:                                                                           # ... without a dashboard
            opener.open(f"http://127.0.0.1:{port}/status", timeout=10)
            raise AssertionError("/status answered: the cluster has a dashboard")
        except urllib.error.HTTPError as exc:
            assert exc.code == 404, exc.code
    assert not [w for w in caught if "already in use" in str(w.message)]
finally:
    hold.close()
print("ok")
"""


def test_local_cluster_has_no_dashboard_and_does_not_take_port_8787():
    # in a fresh interpreter: a cluster with a dashboard started earlier in the same process (the runner's tests)
    # registers the dashboard's routes for every later scheduler of that process
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _NO_DASHBOARD_CHECK], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stdout + r.stderr


@pytest.mark.parametrize("kwargs,name", [
    (dict(Ee=[-1.0]), "Ee"), (dict(Ee=[]), "Ee"), (dict(Ee=[[400.0]]), "Ee"), (dict(Ee=["a"]), "Ee"),
    (dict(Ev=[np.nan]), "Ev"), (dict(Ev=[-5.0]), "Ev"), (dict(Ev=[25.0, 25.0]), "Ev"),
    (dict(forcing_scale=[0.0]), "forcing_scale"), (dict(forcing_scale=[1e3]), "forcing_scale"),
    (dict(gamma_span=(0.3, 0.2)), "gamma_span"), (dict(hb_modes=0), "hb_modes"), (dict(hb_harmonics=1.5), "hb_harmonics"),
    (dict(mm_order=-1), "mm_order"), (dict(n_gamma=3), "n_gamma"), (dict(scheduler=5), "scheduler"),
    (dict(n_workers=0), "n_workers"), (dict(hb_refine=(0, 0)), "hb_refine"), (dict(hb_refine=(-1, 2)), "hb_refine"),
    (dict(hb_refine=(1.5, 2)), "hb_refine"), (dict(hb_refine=4), "hb_refine"), (dict(hb_refine=(True, 2)), "hb_refine"),
    (dict(hb_refine=(4, 2, 1)), "hb_refine"), (dict(ref_tol=0.0), "ref_tol"), (dict(ref_tol=1.0), "ref_tol"),
    (dict(ref_tol="1e-4"), "ref_tol"),
])
def test_bad_grid_input_is_a_value_error_naming_the_parameter(kwargs, name):
    args = dict(Ee=[400.0], Ev=[25.0], forcing_scale=[1.0], scheduler="serial")
    args.update(kwargs)
    with pytest.raises(ValueError, match=name) as exc:
        _map(**args)
    assert "allowed" in str(exc.value) and repr(kwargs[name]) in str(exc.value)     # the value and the range


@pytest.mark.parametrize("kwargs,name", [
    (dict(Ee="400"), "Ee"), (dict(Ee=[True, 5]), "Ee"), (dict(Ev=["25"]), "Ev"), (dict(forcing_scale=[1.0, False]),
                                                                                 "forcing_scale"),
])
def test_strings_and_booleans_on_an_axis_are_rejected_not_read_as_floats(kwargs, name, monkeypatch):
    """Issue #20: numpy read Ee='400' as 400.0 and [True, 5] as [1.0, 5.0]."""
    def computed(*a, **k):
        raise AssertionError("the grid was computed")

    monkeypatch.setattr(maps, "point_summary", computed)
    args = dict(Ee=[400.0], Ev=[25.0], forcing_scale=[1.0], scheduler="serial")
    args.update(kwargs)
    with pytest.raises(ValueError, match=name) as exc:
        _map(**args)
    assert "allowed" in str(exc.value) and ("not a number" in str(exc.value))


def test_select_validates():
    m = maps.ValidityMap(columns={c: np.zeros(3) for c in maps.COLUMNS}, Ee=(1.0,), Ev=(0.0,), forcing_scale=(1.0,),
                         gamma_span=SPAN, hb_modes=4, hb_harmonics=3, mm_order=1, n_gamma=201)
    with pytest.raises(ValueError, match="method"):
        m.select("dns", "peak")


def test_lower_fold_of_a_curve_with_a_loop_is_the_primary_one():
    """E_e = 1000, E_v = 25, M = 1: four folds (a loop between the primary pair); the map's lower fold is the
    primary one, not the second-highest fold on the peak's branch (the old rule, a loop fold 0.01 above it)."""
    rows = maps.point_summary(1000.0, 25.0, 1.0, gamma_span=(0.1, 0.4), hb_modes=4, hb_harmonics=3, mm_order=1,
                              n_gamma=201, hb_refine=(2, 2))
    row = {r["method"]: r for r in rows}["ms-multi"]
    mm = multimode.continuation(BeltParameters(Ee=1000.0, Ev=25.0), (0.1, 0.4), k=1, M=1, n_gamma=maps.MM_N_GAMMA,
                                n_seeds=maps.MM_N_SEEDS)
    assert mm.folds.size == 4
    assert row["fold_lower"] == pytest.approx(mm.folds.min(), abs=1e-12)
    assert row["fold_upper"] == pytest.approx(mm.folds.max(), abs=1e-12)
    old = mm.folds[np.argsort(-mm.fold_amplitude, kind="stable")[1]]
    assert old - row["fold_lower"] > 0.005
    assert row["mm_order"] == 1 and np.isnan(row["mm_last_change"])


def test_multimode_truncation_converged_by_default():
    rows = maps.point_summary(400.0, 25.0, 1.0, gamma_span=SPAN, hb_modes=4, hb_harmonics=3, n_gamma=201,
                              hb_refine=(2, 2))
    row = {r["method"]: r for r in rows}["ms-multi"]
    mm = multimode.continuation(BeltParameters(Ee=400.0, Ev=25.0, e1=BeltParameters.E1_PAPER), SPAN, k=1,
                                n_gamma=maps.MM_N_GAMMA, n_seeds=maps.MM_N_SEEDS)
    assert row["mm_order"] == mm.M >= 3 and mm.levels_agree
    assert row["mm_last_change"] == pytest.approx(max(mm.last_change.values())) and row["mm_last_change"] < 1e-3
    assert row["peak"] == pytest.approx(readout.peak(mm).value, rel=1e-12)


@pytest.mark.parametrize("kwargs,name", [(dict(ref_level="window"), "ref_level"), (dict(hb_extra=-1), "hb_extra"),
                                         (dict(hb_extra=1.5), "hb_extra")])
def test_bad_point_options_are_value_errors_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        maps.point_summary(400.0, 25.0, 1.0, gamma_span=SPAN, hb_modes=4, hb_harmonics=3, mm_order=1, n_gamma=201,
                           **kwargs)


def test_local_refined_reference_agrees_with_the_whole_span():
    """The refined reference on windows around the coarse peak and folds (the default) reads the same peak and folds
    as on the whole span: the reference's changes agree within the peak's read-out (1e-5) and the fold location; the
    multi-mode rows with the former resolution (301 points, 5 seeds) within its read-out."""
    kw = dict(gamma_span=(0.15, 0.4), hb_modes=6, hb_harmonics=3, mm_order=2, n_gamma=201, hb_refine=(2, 2),
              hb_extra=0)
    local = {r["method"]: r for r in maps.point_summary(400.0, 25.0, 1.0, **kw)}
    whole = {r["method"]: r for r in maps.point_summary(400.0, 25.0, 1.0, ref_level="whole", **kw)}
    hb_l, hb_w = local["hb"], whole["hb"]
    assert np.isfinite(hb_w["fold_upper"]) and np.isfinite(hb_w["fold_lower"])
    assert hb_l["peak"] == pytest.approx(hb_w["peak"], rel=1e-5)         # the refined level, local or whole
    assert hb_l["fold_upper"] == pytest.approx(hb_w["fold_upper"], abs=1e-9)
    assert hb_l["ref_change_peak"] == pytest.approx(hb_w["ref_change_peak"], abs=1e-5)
    for q in ("fold_upper", "fold_lower"):
        assert hb_l[f"ref_change_{q}"] == pytest.approx(hb_w[f"ref_change_{q}"], abs=1e-9)
    mm_l, mm_w = local["ms-multi"], whole["ms-multi"]
    assert mm_l["peak"] == pytest.approx(mm_w["peak"], rel=1e-5)
    assert mm_l["fold_upper"] == pytest.approx(mm_w["fold_upper"], abs=1e-9)
    assert mm_l["fold_lower"] == pytest.approx(mm_w["fold_lower"], abs=1e-9)


def test_validity_figure_names_in_its_legend_and_caption_only_what_it_draws(small_map, tmp_path, caption_fits):
    """The page's captions (in its template) against the figures of a small map; the paper's cases in the legend."""
    from conftest import glue_figure_captions

    from beltvib.figures.maps import unresolved_note, validity_figure

    texts = glue_figure_captions("validity_maps.md")
    for method, key in (("ms-single", "fig_single"), ("ms-multi", "fig_multi")):
        note = unresolved_note(small_map, method)
        assert f"{key}_unresolved" in texts[key]
        drawn = caption_fits(validity_figure(small_map, method, tmp_path / f"{key}.png"), texts[key] + " " + note)
        assert ("hatched" in drawn) == note.startswith("Hatched") and "stars" in drawn
    with pytest.raises(ValueError, match="method"):
        unresolved_note(small_map, "hb")


def test_reference_refined_until_two_levels_agree():
    """The rule: refined in steps of hb_refine until the three changes are below ref_tol, at most hb_extra levels
    beyond the first refinement; the finest level is the reference and its last change is stored."""
    kw = {**KW, "mm_order": 0}
    loose = maps.point_summary(400.0, 25.0, 1.0, **{**kw, "hb_extra": 2, "ref_tol": 0.5})
    tight = maps.point_summary(400.0, 25.0, 1.0, **{**kw, "hb_extra": 1, "ref_tol": 1e-12})
    first = maps.point_summary(400.0, 25.0, 1.0, **kw)
    hb = {name: next(r for r in rows if r["method"] == "hb") for name, rows in
          (("loose", loose), ("tight", tight), ("first", first))}
    assert (hb["loose"]["n_modes"], hb["loose"]["harmonics"]) == FINE and hb["loose"]["ref_meets_tol"]
    assert (hb["tight"]["n_modes"], hb["tight"]["harmonics"]) == (8, 7) and not hb["tight"]["ref_meets_tol"]
    # the last change is that of (8, 7) against (6, 5), not the first refinement's
    assert hb["tight"]["ref_change_fold_upper"] != hb["first"]["ref_change_fold_upper"]
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=BeltParameters.E1_PAPER)
    top = harmonic_balance.continuation(p, SPAN, n_modes=8, harmonics=7)
    assert hb["tight"]["fold_upper"] == pytest.approx(readout.fold_pair(top).upper, abs=1e-6)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="hb_extra"):
            maps.MapSettings([400.0], [25.0], [1.0], **{**KW, "hb_extra": bad})
    with pytest.raises(ValueError, match="hb_extra"):
        maps.point_summary(400.0, 25.0, 1.0, **{**kw, "hb_extra": -1})
