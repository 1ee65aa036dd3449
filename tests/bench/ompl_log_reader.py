"""An independent reader of OMPL benchmark logs, for the tests.

It re-implements, step for step, the parsing logic of ``readBenchmarkLog`` in OMPL's
``scripts/ompl_benchmark_statistics.py`` (ompl/ompl on GitHub, the version that writes the
``experiments`` / ``plannerConfigs`` / ``enums`` / ``runs`` / ``progress`` tables Planner Arena
reads), written afresh rather than copied:

* each header value is one line, recognised by fixed words at fixed token positions (e.g. the
  words at positions -2 and -1 of "0 is the random seed" are "random" and "seed"); an optional
  line that does not match is "un-read" (seek back) and skipped;
* the set-up and the cpu information are blocks between "<<<|" and "|>>>" lines;
* per planner: its name (the whole line), "N common properties" and N lines, "K properties for
  each run" and K lines "words TYPE" (the column is the words joined by "_"), "R runs" and R
  lines of values each followed by "; ", then either "." or a progress block ("P progress
  properties for each run", P lines, "R runs", R lines of "v,v,...,;" groups) and the ".";
* values that are empty, "nan" or "inf" are stored as NULL.

Like the script, it loads everything into SQLite with the same table layout (``ALTER TABLE runs
ADD <column> <TYPE>``), so a property name that is not a valid column name fails here too.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from typing import IO


class LogFormatError(Exception):
    pass


@dataclass
class ParsedLog:
    connection: sqlite3.Connection
    experiment: dict
    planners: list[str]

    def runs(self, planner: str) -> list[dict]:
        cursor = self.connection.execute(
            "SELECT runs.* FROM runs JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id "
            "WHERE plannerConfigs.name = ? ORDER BY runs.id",
            (planner,),
        )
        names = [column[0] for column in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor.fetchall()]

    def progress(self, run_id: int) -> list[dict]:
        cursor = self.connection.execute(
            "SELECT * FROM progress WHERE runid = ? ORDER BY time", (run_id,)
        )
        names = [column[0] for column in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor.fetchall()]

    def enum(self, name: str) -> list[str]:
        rows = self.connection.execute(
            "SELECT description FROM enums WHERE name = ? ORDER BY value", (name,)
        )
        return [row[0] for row in rows]


def _value(stream: IO[str], index: int, expected: dict[int, str] | None, optional: bool):
    start = stream.tell()
    tokens = stream.readline().split()
    for position, word in (expected or {}).items():
        if len(tokens) <= abs(position) - (position < 0) or tokens[position] != word:
            if optional:
                stream.seek(start)
                return None
            raise LogFormatError(f"expected {expected} in {' '.join(tokens)!r}")
    return tokens[index]


def _block(stream: IO[str], optional: bool) -> str | None:
    start = stream.tell()
    line = stream.readline()
    if not line.startswith("<<<|"):
        if optional:
            stream.seek(start)
            return None
        raise LogFormatError("expected <<<|")
    text = ""
    line = stream.readline()
    while not line.startswith("|>>>"):
        if line == "":
            raise LogFormatError("missing |>>>")
        text += line
        line = stream.readline()
    return text


def _null(value: str):
    return None if not value or value in ("nan", "inf") else value


def read_benchmark_log(stream: IO[str]) -> ParsedLog:
    db = sqlite3.connect(":memory:")
    db.executescript(
        """CREATE TABLE experiments (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512),
        totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER, version VARCHAR(128),
        hostname VARCHAR(1024), cpuinfo TEXT, date DATETIME, seed VARCHAR(24), setup TEXT);
        CREATE TABLE plannerConfigs (id INTEGER PRIMARY KEY AUTOINCREMENT,
        name VARCHAR(512) NOT NULL, settings TEXT);
        CREATE TABLE enums (name VARCHAR(512), value INTEGER, description TEXT,
        PRIMARY KEY (name, value));
        CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER,
        plannerid INTEGER);
        CREATE TABLE progress (runid INTEGER, time REAL, PRIMARY KEY (runid, time));"""
    )
    start = stream.tell()
    library = _value(stream, 0, {1: "version"}, optional=True) or "OMPL"
    stream.seek(start)
    version = _value(stream, -1, {1: "version"}, optional=True) or "0.0.0"
    name = _value(stream, -1, {0: "Experiment"}, optional=False)
    property_count = int(
        _value(stream, 0, {-2: "experiment", -1: "properties"}, optional=True) or 0
    )
    properties = {}
    for _ in range(property_count):
        left, value = stream.readline().strip().split(" = ")
        words = left.split(" ")
        properties["".join(words[:-1]).replace("-", "_")] = (value, words[-1])
    hostname = _value(stream, -1, {0: "Running"}, optional=False)
    date_line = stream.readline()
    if not date_line.startswith("Starting"):
        raise LogFormatError("expected 'Starting at'")
    date = " ".join(date_line.split()[2:])
    setup = _block(stream, optional=False)
    cpuinfo = _block(stream, optional=True)
    seed = _value(stream, 0, {-2: "random", -1: "seed"}, optional=False)
    time_limit = float(_value(stream, 0, {-3: "seconds", -2: "per", -1: "run"}, optional=False))
    memory_limit = float(_value(stream, 0, {-3: "MB", -2: "per", -1: "run"}, optional=False))
    runs_text = _value(stream, 0, {-3: "runs", -2: "per", -1: "planner"}, optional=True)
    run_count = int(runs_text) if runs_text is not None else -1
    total_time = float(_value(stream, 0, {-3: "collect", -2: "the", -1: "data"}, optional=False))
    enum_count = int(_value(stream, 0, {-2: "enum"}, optional=True) or 0)
    for _ in range(enum_count):
        enum = stream.readline()[:-1].split("|")
        for index, description in enumerate(enum[1:]):
            db.execute("INSERT INTO enums VALUES (?, ?, ?)", (enum[0], index, description))
    for column, (_, sql_type) in sorted(properties.items()):
        db.execute(f"ALTER TABLE experiments ADD {column} {sql_type}")
    experiment = {
        "name": name,
        "version": f"{library} {version}",
        "hostname": hostname,
        "date": date,
        "setup": setup,
        "cpuinfo": cpuinfo,
        "seed": seed,
        "timelimit": time_limit,
        "memorylimit": memory_limit,
        "runcount": run_count,
        "totaltime": total_time,
        "properties": properties,
    }
    cursor = db.execute(
        "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, version, "
        "hostname, cpuinfo, date, seed, setup) VALUES (?,?,?,?,?,?,?,?,?,?,?)",
        (
            name,
            total_time,
            time_limit,
            memory_limit,
            run_count,
            experiment["version"],
            hostname,
            cpuinfo,
            date,
            seed,
            setup,
        ),
    )
    experiment_id = cursor.lastrowid
    planner_count = int(_value(stream, 0, {-1: "planners"}, optional=False))
    planners = []
    for _ in range(planner_count):
        planner = stream.readline()[:-1]
        planners.append(planner)
        common = int(stream.readline().split()[0])
        settings = "".join(stream.readline() + ";" for _ in range(common))
        planner_id = db.execute(
            "INSERT INTO plannerConfigs VALUES (?, ?, ?)", (None, planner, settings)
        ).lastrowid
        existing = {row[1] for row in db.execute("PRAGMA table_info(runs)")}
        columns = ["experimentid", "plannerid"]
        for _ in range(int(stream.readline().split()[0])):
            field = stream.readline().split()
            column = "_".join(field[:-1])
            if column not in existing:
                db.execute(f"ALTER TABLE runs ADD {column} {field[-1]}")
                existing.add(column)
            columns.append(column)
        insert = f"INSERT INTO runs ({','.join(columns)}) VALUES ({','.join('?' * len(columns))})"
        run_ids = []
        for _ in range(int(stream.readline().split()[0])):
            values = [_null(v) for v in stream.readline().split("; ")[:-1]]
            if len(values) != len(columns) - 2:
                raise LogFormatError(f"{planner}: {len(values)} values for {len(columns) - 2}")
            run_ids.append(db.execute(insert, [experiment_id, planner_id, *values]).lastrowid)
        next_line = stream.readline().strip()
        if next_line != ".":
            existing = {row[1] for row in db.execute("PRAGMA table_info(progress)")}
            progress_columns = ["runid"]
            for _ in range(int(next_line.split()[0])):
                field = stream.readline().split()
                column = "_".join(field[:-1])
                if column not in existing:
                    db.execute(f"ALTER TABLE progress ADD {column} {field[-1]}")
                    existing.add(column)
                progress_columns.append(column)
            insert = (
                f"INSERT INTO progress ({','.join(progress_columns)}) "
                f"VALUES ({','.join('?' * len(progress_columns))})"
            )
            for index in range(int(stream.readline().split()[0])):
                for sample in stream.readline().split(";")[:-1]:
                    values = [_null(v) for v in sample.split(",")[:-1]]
                    if len(values) != len(progress_columns) - 1:
                        raise LogFormatError(f"{planner}: progress sample {sample!r}")
                    db.execute(insert, [run_ids[index], *values])
            if stream.readline().strip() != ".":
                raise LogFormatError(f"{planner}: missing the '.' end marker")
    if stream.read().strip():
        raise LogFormatError("text after the last planner")
    db.commit()
    return ParsedLog(db, experiment, planners)
