"""CSV text of all-float tables, byte for byte as pandas writes them, several times faster.

`DataFrame.to_csv(index=False, float_format=F)` formats each float through a
per-cell Python formatter with a missing-value test: about 0.1 s for one
figure trace (2,400 rows x 20 columns), half a second of a paper sweep's
2 s. Formatting each column with `F % value` over a plain list gives the same
text: pandas also writes `F % value` for every value that is not NaN, and an
empty field for NaN (inf is written `inf` by both). Tables this does not
cover (a non-float column, a header that would need quoting) go to pandas.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

#: Characters that make pandas (csv.QUOTE_MINIMAL) quote a header field.
_QUOTED = set(',"\r\n')


def float_frame_csv(frame: pd.DataFrame, *, float_format: str) -> str:
    """The text `frame.to_csv(index=False, float_format=float_format)` returns.

    Args:
        frame: the table; fast only where every column is float64.
        float_format: a %-format for one float, e.g. "%.10g".
    """
    names = [str(c) for c in frame.columns]
    simple = all(dtype == np.float64 for dtype in frame.dtypes) and not any(
        _QUOTED & set(n) or n != n.strip() or n == "" for n in names
    )
    # csv quotes a row's lone empty field, so one column goes to pandas too.
    if not simple or len(frame.columns) < 2:
        return frame.to_csv(index=False, float_format=float_format)
    columns = []
    for name in frame.columns:
        values = frame[name].to_numpy().tolist()
        columns.append([float_format % v if not math.isnan(v) else "" for v in values])
    lines = [",".join(names)]
    lines += map(",".join, zip(*columns, strict=True))
    return "\n".join(lines) + "\n"
