"""Controllers from outside finroll: the docs page's example, ``module:Class``, entry points.

The example of docs/writing-a-controller.md is taken from the page as it is: its first Python
block becomes the module ``rate_damper.py`` of a tiny plugin package, its TOML block the
package's entry points (a ``.dist-info`` folder in a temporary site folder, which is what
``pip install`` leaves), and its second Python block runs as written. The command-line
checks run ``finroll`` in fresh processes with that site folder on ``PYTHONPATH``, as a user
who installed the package would, and the sweep runs on two worker processes.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from finroll.controllers import registry
from finroll.controllers.checker import check_controller
from finroll.errors import FinrollError
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.studies.reproduce import fin_authority

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "writing-a-controller.md"
DIST = "finroll-rate-damper"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)


def _entry_points() -> dict[str, str]:
    (block,) = _blocks("toml")
    return tomllib.loads(block)["project"]["entry-points"]["finroll.controllers"]


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A site folder holding the page's plugin package, as pip would install it."""
    root = tmp_path_factory.mktemp("site")
    (root / "rate_damper.py").write_text(_blocks("python")[0], encoding="utf-8")
    info = root / "finroll_rate_damper-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {DIST}\nVersion: 0.1\n")
    lines = [f"{name} = {target}" for name, target in _entry_points().items()]
    (info / "entry_points.txt").write_text("[finroll.controllers]\n" + "\n".join(lines) + "\n")
    return root


@pytest.fixture
def installed(site: Path, monkeypatch: pytest.MonkeyPatch):
    """The plugin on ``sys.path`` of this process and registered; removed afterwards."""
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    before = dict(registry.REGISTRY)
    added = registry.load_plugins()
    yield added
    registry.REGISTRY.clear()
    registry.REGISTRY.update(before)
    sys.modules.pop("rate_damper", None)


def _short_paper():
    return load_scenario("paper").replace(duration=60.0, transient=20.0)


def test_the_entry_point_is_registered_from_the_installed_metadata(installed):
    assert installed == ["rate-damper"]
    s = registry.spec("rate-damper")
    assert (s.entry_point, s.plugin) == ("rate_damper:RateDamper", DIST)
    assert s.headline().startswith("Fin angle -gain * roll rate")
    assert f"from the installed package {DIST}" in registry.describe("rate-damper")
    assert registry.load_plugins() == []  # seen once: not registered twice


def test_a_plugin_may_not_take_a_builtin_name(installed, site, tmp_path, monkeypatch):
    info = tmp_path / "evil-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: evil\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[finroll.controllers]\npid = rate_damper:RateDamper\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    with pytest.warns(UserWarning, match="'pid' of evil .* is skipped"):
        assert registry.load_plugins() == []
    assert registry.spec("pid").entry_point == "finroll.controllers.baselines.pid:PID"


def test_the_page_example_runs_as_written(installed, capsys):
    exec(compile(_blocks("python")[1], str(PAGE), "exec"), {})
    out = capsys.readouterr().out
    assert re.fullmatch(r"ok -?\d+\.\d % roll reduction\n", out)


def test_the_plugin_passes_the_checker_and_damps_the_roll(installed):
    sc = _short_paper()
    problem = sc.control_problem()
    cls = registry.spec("rate-damper").load()
    check_controller(cls(problem), problem)
    cmp = run_comparison(sc, ["rate-damper", "rate_damper:RateDamper"])
    # the name and the "module:Class" are one controller: the same metrics
    by_name, by_path = cmp.runs["rate-damper"], cmp.runs["rate_damper:RateDamper"]
    assert by_name.metrics == by_path.metrics
    # Rate feedback only adds damping: the roll goes down, by no more than the fins'
    # authority allows against this wave (fin_authority's bound, an independent estimate).
    rr = by_name.metrics["roll_reduction_pct"]
    tau0 = float(abs(cmp.reference.tau_d).max())
    bound = fin_authority(cmp.resolved.truth, tau0)["reduction_bound_pct"]
    assert 0.5 < rr <= bound


def test_a_class_alone_is_a_comparison_of_one(installed):
    cls = registry.spec("rate-damper").load()
    cmp = run_comparison(_short_paper(), cls, options={"rate-damper": {"gain_s": 2.0}})
    assert cmp.names == ["rate-damper"] and cmp.ok  # a class runs under its name
    with pytest.raises(FinrollError, match="two controllers are labelled 'rate-damper'"):
        run_comparison(_short_paper(), [cls, "rate-damper"])


def test_bad_module_class_names_fail_in_one_line():
    with pytest.raises(FinrollError, match="cannot import it: ModuleNotFoundError"):
        registry.spec("no_such_module_xyz:Thing")
    with pytest.raises(FinrollError, match="not a controller class"):
        registry.spec("math:pi")
    with pytest.raises(FinrollError, match=r"expected 'package\.module:Class'"):
        registry.spec("a b:c")


def _finroll(site: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT / "src")])}
    return subprocess.run(
        [sys.executable, "-m", "finroll.cli.main", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


def test_every_command_finds_the_installed_plugin(site, tmp_path):
    listing = _finroll(site, "controllers", cwd=tmp_path)
    assert listing.returncode == 0, listing.stderr
    line = next(ln for ln in listing.stdout.splitlines() if ln.startswith("rate-damper"))
    assert "ok" in line and "Fin angle -gain * roll rate" in line

    scenario = tmp_path / "short.toml"
    paper = (ROOT / "src" / "finroll" / "scenarios" / "paper.toml").read_text()
    short = paper.replace("duration_s = 200.0", "duration_s = 40.0")
    scenario.write_text(short.replace("transient_s = 60.0", "transient_s = 10.0"))
    run = _finroll(
        site,
        "run",
        "--scenario",
        str(scenario),
        "--controller",
        "rate-damper",
        "--json",
        "-",
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["outcome"] == "ok"

    both = "rate-damper,rate_damper:RateDamper"
    compare = _finroll(
        site,
        "compare",
        "--scenario",
        str(scenario),
        "--controllers",
        both,
        "--out",
        "cmp",
        cwd=tmp_path,
    )
    assert compare.returncode == 0, compare.stderr
    assert "rate_damper:RateDamper" in (tmp_path / "cmp" / "metrics.csv").read_text()

    config = tmp_path / "sweep.toml"
    config.write_text(
        '[campaign]\nname = "plug"\nbase = "ss5"\nduration_s = 40.0\n'
        "transient_s = 10.0\n[axes]\nseeds = [1, 2]\nsea_states = [5]\n"
        'controllers = ["rate-damper", "rate_damper:RateDamper"]\n'
    )
    sweep = _finroll(site, "sweep", str(config), "--out", "sw", "--workers", "2", cwd=tmp_path)
    assert sweep.returncode == 0, sweep.stderr
    from finroll.sweep.tables import read_table

    rows = read_table(next((tmp_path / "sw").glob("results.*")))
    assert sorted(r["controller"] for r in rows) == sorted(
        ["rate-damper", "rate_damper:RateDamper"] * 2
    )
    assert {r["status"] for r in rows} == {"ok"} and len({r["worker"] for r in rows}) >= 1

    at_sea = _finroll(
        site,
        "at-sea",
        "--controllers",
        "rate-damper",
        "--studies",
        "at-sea",
        "--seeds",
        "1",
        "--duration",
        "40",
        "--workers",
        "2",
        "--out",
        "sea",
        cwd=tmp_path,
    )
    assert at_sea.returncode == 0, at_sea.stderr
    table = json.loads((tmp_path / "sea" / "studies.json").read_text())["at-sea"]
    assert {e["controller"] for e in table} == {"rate-damper"} and table[0]["failed"] == 0


# Issue 19, item 4: a plugin that exits, raises or crashes when imported -------------------------
HOSTILE_PLUGINS = {
    "exits": ("plugin_exits", "import sys\nsys.exit(7)\n"),
    "raises": ("plugin_raises", "raise RuntimeError('broken at import')\n"),
    "aborts": ("plugin_aborts", "import os\nos.abort()\n"),
}


@pytest.fixture(scope="module")
def hostile_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A site folder with three installed plugins that misbehave when imported; each class
    has a docstring, which the listing shows without importing it."""
    root = tmp_path_factory.mktemp("hostile")
    lines = []
    for name, (module, body) in HOSTILE_PLUGINS.items():
        doc = f'class C:\n    """A controller that {name} when imported."""\n'
        (root / f"{module}.py").write_text(body + doc)
        lines.append(f"{name} = {module}:C")
    info = root / "finroll_hostile-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: finroll-hostile\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[finroll.controllers]\n" + "\n".join(lines) + "\n")
    (root / "calm.toml").write_text("duration_s = 5.0\n")
    return root


def _one_line(done: subprocess.CompletedProcess[str]) -> str:
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert "internal error" not in lines[0], lines[0]
    return lines[0]


def test_the_listing_survives_plugins_that_exit_raise_or_crash_at_import(hostile_site, tmp_path):
    listing = _finroll(hostile_site, "controllers", cwd=tmp_path)
    assert listing.returncode == 0 and not listing.stderr, listing
    for name in HOSTILE_PLUGINS:  # listed, with the docstring read from the source
        line = next(ln for ln in listing.stdout.splitlines() if ln.startswith(name))
        assert f"A controller that {name} when imported" in line
        assert "(plugin finroll-hostile)" in line
    assert any(ln.startswith("passive") for ln in listing.stdout.splitlines())


@pytest.mark.parametrize(
    ("name", "why"), [("exits", "SystemExit: 7"), ("raises", "RuntimeError: broken at import")]
)
def test_using_a_plugin_that_fails_at_import_is_one_line_exit_2(hostile_site, tmp_path, name, why):
    calm = str(hostile_site / "calm.toml")
    for argv in (
        ["run", "--scenario", calm, "--controller", name],
        ["compare", "--scenario", calm, "--controllers", f"pid,{name}", "--out", "o"],
        ["controllers", name],
    ):
        done = _finroll(hostile_site, *argv, cwd=tmp_path)
        line = _one_line(done)
        assert done.returncode == 2, (argv, done.returncode, line)
        assert f"controller {name!r} of the installed package finroll-hostile" in line
        assert why in line
    assert not (tmp_path / "o").exists()


def test_other_controllers_run_with_the_broken_plugins_installed(hostile_site, tmp_path):
    calm = str(hostile_site / "calm.toml")
    done = _finroll(
        hostile_site, "run", "--scenario", calm, "--controller", "pid", "--json", "-", cwd=tmp_path
    )
    assert done.returncode == 0 and json.loads(done.stdout)["outcome"] == "ok", done.stderr


def test_the_docstring_is_read_without_running_a_package_init(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg19"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(f"open({str(tmp_path / 'ran')!r}, 'w').close()\n")
    (pkg / "ctrl.py").write_text('class K:\n    """Roll damper, 3 gains."""\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert registry.static_docstring("pkg19.ctrl:K") == "Roll damper, 3 gains."
    assert registry.static_docstring("pkg19.ctrl:Missing") is None
    assert registry.static_docstring("no_such_pkg_19.x:K") is None
    assert not (tmp_path / "ran").exists() and "pkg19" not in sys.modules
