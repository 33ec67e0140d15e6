"""The Parquet copy of a sweep table, streamed from its CSV so that the two agree (issue 10)."""

from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.sweeps.folder import atomic, read_table

#: Rows per Parquet row group, and per chunk the table is read back in. The
#: CSV is read twice, a chunk at a time: once for each column's type over
#: the whole table, once to write; so the parent's memory does not grow with
#: the sweep. Writing a 100,000-row table raised the peak RSS by 55 MB more
#: than a 1,000-row one at 65,536 rows a chunk, 18 MB at 8,192
#: (docs/performance.md).
PARQUET_ROW_GROUP = 8192


def write_parquet(table_path: pathlib.Path, *, chunk_rows: int = PARQUET_ROW_GROUP) -> None:
    """The Parquet copy of the table beside it, read back from the CSV so the two agree.

    Streams: the file equals, byte for byte, what reading the whole CSV and
    `to_parquet(index=False, row_group_size=chunk_rows)` writes (one row
    group for tables up to `chunk_rows` rows, as `to_parquet` writes them).
    A table whose columns' types the chunks cannot settle alone (a column of
    numbers in one chunk and text in another) is read whole instead.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        dtypes, sample = _column_types(read_table(table_path, chunksize=chunk_rows))
    except _UnsettledError:
        dtypes = None
    with atomic(table_path.with_suffix(".parquet")) as tmp:
        if dtypes is None:  # no rows, or types only the whole table settles
            read_table(table_path).to_parquet(tmp, index=False, row_group_size=chunk_rows)
        else:
            # The whole table's schema, types and pandas' metadata, from one row of its values.
            one = pd.DataFrame({c: pd.Series([sample.get(c, np.nan)]).astype(t) for c, t in dtypes.items()})
            schema = pa.Table.from_pandas(one, preserve_index=False).schema
            with pq.ParquetWriter(tmp, schema) as writer:
                for chunk in read_table(table_path, chunksize=chunk_rows):
                    table = pa.Table.from_pandas(chunk.astype(dtypes), schema=schema, preserve_index=False)
                    writer.write_table(table, row_group_size=chunk_rows)


class _UnsettledError(Exception):
    """A column's type differs between chunks in a way only the whole table settles."""


def _column_types(chunks) -> tuple[dict | None, dict]:
    """Each column's type over all chunks, as pandas infers it reading the whole table, and a value of each.

    A column of text in one chunk and empty cells alone in another is text;
    an int column with an empty cell in some chunk is float. Anything else
    that differs raises _UnsettledError.
    """
    dtypes, sample = None, {}
    for chunk in chunks:
        filled = chunk.notna().any()
        for column in chunk.columns:
            if column not in sample and filled[column]:
                sample[column] = chunk[column][chunk[column].notna()].iloc[0]
        if dtypes is None:
            dtypes, numbers = chunk.dtypes.to_dict(), {}
        for column, other in chunk.dtypes.items():
            mine = dtypes[column]
            if not _is_text(other):
                numbers[column] = numbers.get(column, False) or bool(filled[column])
            if mine == other:
                continue
            if _is_text(mine) != _is_text(other):
                if numbers.get(column):  # numbers in a text column: pandas keeps their text
                    raise _UnsettledError(column)
                dtypes[column] = mine if _is_text(mine) else other
            elif (
                not _is_text(mine)
                and not pd.api.types.is_bool_dtype(mine)
                and not pd.api.types.is_bool_dtype(other)
            ):
                dtypes[column] = np.result_type(mine, other)
            else:
                raise _UnsettledError(column)
    return dtypes, sample


def _is_text(dtype) -> bool:
    return not pd.api.types.is_numeric_dtype(dtype)
