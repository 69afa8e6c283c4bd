"""Reading a study's results.csv (and the name in study.json)."""
import csv
import json
import math
import os
import re
import sys

from . import PROG

SCENE_AXES = ("amplitude", "elevation_deg", "frequency", "resolution")

STRING_COLUMNS = {"key", "method", "integrator", "resolution", "image"}

NUMERIC_COLUMNS = {
    "spp", "dicing_rate", "step", "amplitude", "elevation_deg", "frequency",
    "width", "height", "seed", "render_s", "total_s", "rays_per_s",
    "triangles", "dicing_s", "bvh_s", "peak_memory_bytes",
    "process_peak_rss_bytes", "rmse", "relmse", "flip", "psnr",
    "silhouette_pixels", "silhouette_iou", "interior_rmse", "interior_pixels",
}

REQUIRED_COLUMNS = ("key", "method", "spp")

RESOLUTION_RE = re.compile(r"^(\d+)x(\d+)$")


class StudyInputError(Exception):
    """results.csv is missing or malformed; the message names the problem."""


def read_results(path, required=REQUIRED_COLUMNS, numeric=()):
    """Reads a study's results.csv into a list of dicts, one per key.

    Known numeric columns (and the extra `numeric` ones) become floats
    ("nan"/"inf" included); empty cells become None; unknown columns stay
    strings.  A repeated key keeps its last row, at its first position.
    Raises StudyInputError for a missing or empty file, missing `required`
    columns, a row of the wrong length or a cell that is not a number.
    """
    numeric = set(NUMERIC_COLUMNS) | set(numeric)
    try:
        f = open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        raise StudyInputError("no such file") from None
    except OSError as e:
        raise StudyInputError(e.strerror or str(e)) from None
    rows = {}
    with f:
        reader = csv.reader(f)
        header = None
        try:
            for fields in reader:
                if not any(x.strip() for x in fields):
                    continue
                if header is None:
                    header = [x.strip() for x in fields]
                    missing = [c for c in required if c not in header]
                    if missing:
                        raise StudyInputError(
                            "missing column(s): " + ", ".join(missing))
                    continue
                line = reader.line_num
                if len(fields) != len(header):
                    raise StudyInputError(
                        f"line {line}: {len(fields)} fields, the header has "
                        f"{len(header)}")
                row = {}
                for name, text in zip(header, fields):
                    row[name] = _cell(name, text.strip(), line, numeric)
                for name in ("key", "method"):
                    if name in row and not row[name]:
                        raise StudyInputError(f"line {line}: empty {name}")
                rows[row.get("key", line)] = row
        except UnicodeDecodeError:
            raise StudyInputError("not UTF-8 text") from None
        except csv.Error as e:
            raise StudyInputError(f"line {reader.line_num}: {e}") from None
    if header is None:
        raise StudyInputError("empty file (no header)")
    if not rows:
        raise StudyInputError("no runs (only a header)")
    return list(rows.values())


def _cell(name, text, line, numeric):
    if text == "":
        return None
    if name == "resolution":
        if not RESOLUTION_RE.match(text):
            raise StudyInputError(
                f"line {line}: resolution '{text}' is not WxH")
        return text
    if name in numeric and name not in STRING_COLUMNS:
        try:
            return float(text)
        except ValueError:
            raise StudyInputError(
                f"line {line}: {name} '{text}' is not a number") from None
    return text


def finite(value):
    """value if it is a finite number, else None."""
    if isinstance(value, (int, float)) and math.isfinite(value):
        return value
    return None


def positive(value):
    value = finite(value)
    return value if value is not None and value > 0 else None


def study_name(directory):
    path = os.path.join(directory, "study.json")
    fallback = os.path.basename(os.path.abspath(directory)) or "study"
    try:
        with open(path, encoding="utf-8") as f:
            name = json.load(f).get("name")
    except FileNotFoundError:
        return fallback
    except (OSError, ValueError, AttributeError) as e:
        print(f"{PROG}: note: {path}: ignored ({e})", file=sys.stderr)
        return fallback
    return str(name) if name else fallback
