"""Stored tables carry a term count and checksum, checked on load (issue 12)."""

from __future__ import annotations

import pytest

from gtm_gym.aero import model as aero_model
from gtm_gym.aero.model import FULL_OUTPUTS, FULL_VARIABLES
from gtm_gym.aero.table import TableFormatError, read_csv


@pytest.fixture()
def stored(tmp_path, monkeypatch):
    """The seed table saved under an imported name (what import-gtmpw writes)."""
    monkeypatch.setenv("GTM_GYM_DATA_DIR", str(tmp_path))
    table = aero_model.load("seed").table
    path = aero_model.user_table_path("copy")
    table.save(path)
    return table, path


def test_saved_table_round_trips_with_count_and_checksum(stored):
    table, path = stored
    text = path.read_text()
    assert f"# terms: {table.n_terms}\n" in text and "# sha256: " in text
    back = aero_model.load("copy").table
    assert back.n_terms == table.n_terms
    assert (back.value == table.value).all()


def test_table_cut_at_a_line_boundary_is_refused(stored):
    table, path = stored
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[: len(lines) // 2]))
    with pytest.raises(TableFormatError, match="truncated") as e:
        aero_model.load("copy")
    assert str(path) in str(e.value)


def test_header_only_table_is_refused(stored):
    _, path = stored
    head = [ln for ln in path.read_text().splitlines(keepends=True) if ln.startswith("#")]
    header_row = next(
        ln for ln in path.read_text().splitlines(keepends=True) if ln.startswith("output,")
    )
    path.write_text("".join(head) + header_row)
    with pytest.raises(TableFormatError) as e:
        aero_model.load("copy")
    assert str(path) in str(e.value)
    # without the count/checksum lines (a file given by path): still a clear error
    bare = path.with_name("bare.csv")
    bare.write_text("# alpha0_deg: 16\n" + header_row)
    with pytest.raises(TableFormatError, match="no terms"):
        read_csv(bare, FULL_VARIABLES, FULL_OUTPUTS)


def test_altered_value_and_missing_checksum_are_refused(stored):
    _, path = stored
    text = path.read_text()
    rows = text.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(rows) if ln.startswith("X,"))
    cells = rows[i].split(",")
    cells[-2] = repr(float(cells[-2]) + 1.0)
    rows[i] = ",".join(cells)
    path.write_text("".join(rows))
    with pytest.raises(TableFormatError, match="checksum"):
        aero_model.load("copy")
    path.write_text(
        "".join(
            ln
            for ln in text.splitlines(keepends=True)
            if not ln.startswith(("# terms", "# sha256"))
        )
    )
    with pytest.raises(TableFormatError, match="import it again"):
        aero_model.load("copy")


def test_shipped_tables_still_load():
    assert aero_model.load("seed").table.n_terms > 0
    assert aero_model.load_longitudinal("seed").table.n_terms > 0
