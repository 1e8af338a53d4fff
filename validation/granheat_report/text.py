"""Number and table formatting for REPORT.md and the claims table."""
import math


def fmt(x, se=None, digits=4):
    """x to `digits` significant digits, with ± se (2 digits) when finite."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if se is None or not math.isfinite(se):
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g} ± {se:.2g}"


def fmt_time(s):
    if s is None or not math.isfinite(s):
        return "n/a"
    return f"{s:.0f} s ({s / 60:.1f} min)" if s < 7200 else f"{s / 3600:.2f} h"


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
    return "\n".join(out)
