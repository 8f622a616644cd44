"""A tiny TOML writer for the tests (the standard library only reads TOML)."""

import datetime
import math


def _key(k: str) -> str:
    bare = k and all(c.isalnum() or c in "_-" for c in k) and k.isascii()
    return k if bare else _string(k)


def _string(s: str) -> str:
    out = ['"']
    for ch in s:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04x}")
        elif 0xD800 <= code <= 0xDFFF:
            out.append("?")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(doc: dict) -> str:
    """TOML text of ``doc``: scalars first, then one [table] per nested dict (inline below that)."""
    lines, tables = [], []
    for k, v in doc.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {value(v)}")
    for name, table in tables:
        lines.append("")
        lines.append(f"[{_key(name)}]")
        subtables = []
        for k, v in table.items():
            if isinstance(v, dict) and v and all(not isinstance(x, dict) for x in v.values()):
                subtables.append((k, v))
            else:
                lines.append(f"{_key(k)} = {value(v)}")
        for k, v in subtables:
            lines.append(f"[{_key(name)}.{_key(k)}]")
            for kk, vv in v.items():
                lines.append(f"{_key(kk)} = {value(vv)}")
    return "\n".join(lines) + "\n"
