"""Bad input, table-driven (issue 15): every row gives the input, the expected error class
and a substring naming the culprit.  Config rows run through the API and, all at once,
through ``uvms-pin check`` in one subprocess; API rows through the API; CLI rows each in
a subprocess.  The tables live in tests/bad_input/."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import uvms_pin
from uvms_pin.campaign.config_paths import parse_path
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS
from . import rows_api, rows_cli, rows_config, rows_io2, rows_model2
from .rows import DELETE, ApiRow, CliRow, ConfigRow

CONFIG_ROWS: list[ConfigRow] = [*rows_config.ROWS, *rows_io2.CONFIG_ROWS, *rows_model2.ROWS]
API_ROWS: list[ApiRow] = [*rows_api.ROWS, *rows_io2.API_ROWS, *rows_model2.API_ROWS]
CLI_ROWS: list[CliRow] = [*rows_cli.ROWS, *rows_io2.CLI_ROWS]


def test_the_table_is_complete():
    """At least 150 rows, unique ids (they name the configs)."""
    ids = [r.id for r in (*CONFIG_ROWS, *API_ROWS, *CLI_ROWS)]
    assert len(ids) >= 150, len(ids)
    assert len(set(ids)) == len(ids), sorted(i for i in ids if ids.count(i) > 1)


def _write_config(row: ConfigRow, folder: Path) -> Path:
    data = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / row.base).raw))
    data["name"] = row.id
    for path, value in row.patch.items():
        *parents, last = parse_path(path, row.id)
        node = data
        for segment in parents:
            node = node.setdefault(segment, {}) if isinstance(segment, str) else node[segment]
        if value is DELETE:
            del node[last]
        else:
            node[last] = value
    # relative paths of the base config resolve against the configs folder
    for part in ("vehicle", "arm"):
        spec = data.get("system", {}).get(part) or {}
        if isinstance(spec, dict) and isinstance(spec.get("urdf"), str) \
                and not spec["urdf"].startswith(("/", "package://")):
            spec["urdf"] = str((CONFIGS / spec["urdf"]).resolve())
    path = folder / f"{row.id}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("row", CONFIG_ROWS, ids=lambda r: r.id)
def test_config_row_through_the_api(row, tmp_path):
    path = _write_config(row, tmp_path)
    with pytest.raises(row.error) as info:
        build_simulator(path).start()
    message = str(info.value)
    assert row.culprit in message, message
    assert row.id in message, message


def test_config_rows_through_the_cli(tmp_path):
    """One ``uvms-pin check`` over every config row: one line each, no traceback."""
    paths = [_write_config(row, tmp_path) for row in CONFIG_ROWS]
    proc = subprocess.run([sys.executable, "-m", "uvms_pin.cli", "check", *map(str, paths)],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("uvms-pin: error: ")]
    assert len(lines) == len(CONFIG_ROWS), proc.stderr[-3000:]
    for row in CONFIG_ROWS:
        mine = [ln for ln in lines if f"{row.id}" in ln]
        assert mine and any(row.culprit in ln for ln in mine), (row.id, mine)


@pytest.mark.parametrize("row", API_ROWS, ids=lambda r: r.id)
def test_api_row(row, tmp_path):
    with pytest.raises(row.error) as info:
        row.call(tmp_path)
    assert row.culprit in str(info.value), str(info.value)


@pytest.mark.parametrize("row", CLI_ROWS, ids=lambda r: r.id)
def test_cli_row(row, tmp_path):
    argv = row.argv(tmp_path)
    env = {**os.environ, **row.env}
    proc = subprocess.run([sys.executable, "-m", "uvms_pin.cli", *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, check=False, env=env)
    assert proc.returncode != 0, proc.stdout[-2000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("uvms-pin: error: ")]
    assert len(errors) == 1 and row.culprit in errors[0], proc.stderr[-3000:]
    if row.after is not None:
        row.after(tmp_path)
