"""Hypothesis strategies shared by the test_fuzz_* tests: arbitrary bytes and mutations of a valid file.

A mutation is a few edits (replace, insert or delete bytes, repeat or drop a line, put an odd token in
place of a number) at positions drawn over the file, so the readers see files that are almost right:
the inputs most likely to slip past a check and end in an exception that is not the reader's own.
"""
import re

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

# Tokens that have broken readers before: units, non-numbers, encodings, separators, quotes.
ODD_TOKENS = [b'nan', b'inf', b'-inf', b'-1', b'0', b'1e308', b'-1e308', b'1e-320', b'2265600', b'', b'"', b"'",
              b',', b',,', b'\n', b'\r\n', b'\x00', b'\xef\xbb\xbf', b'\xff\xfe', b'\xe9', b'true', b'null', b'[]',
              b'{}', b'[' * 50, b'{"a":' * 50, b'#', b'- ', b': ', b'!!python/object:os.system', b'&a *a',
              b'9' * 400, b'0x10', b'1_000', b'\t', b'  ', b'%']
NUMBER = re.compile(rb'-?\d+(\.\d+)?([eE][-+]?\d+)?')

# Each fuzz test stays within a few seconds: a fixed example budget, no deadline on a loaded machine.
FUZZ_SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _apply(data, edits):
    # type: (bytes, list) -> bytes
    for kind, where, payload in edits:
        position = int(where * len(data))
        if kind == 'replace':
            data = data[:position] + payload + data[position + len(payload):]
        elif kind == 'insert':
            data = data[:position] + payload + data[position:]
        elif kind == 'delete':
            data = data[:position] + data[position + max(1, len(payload)):]
        elif kind == 'number':
            numbers = list(NUMBER.finditer(data))
            if numbers:
                match = numbers[int(where * len(numbers))]
                data = data[:match.start()] + payload + data[match.end():]
        else:
            lines = data.split(b'\n')
            index = int(where * len(lines))
            lines[index:index + 1] = [lines[index]] * 2 if kind == 'repeat_line' else []
            data = b'\n'.join(lines)
    return data


def mutations_of(valid):
    # type: (bytes) -> st.SearchStrategy
    """Files made from valid by one to six edits."""
    payload = st.one_of(st.sampled_from(ODD_TOKENS), st.binary(min_size=1, max_size=8))
    edit = st.tuples(st.sampled_from(['replace', 'insert', 'delete', 'number', 'number', 'number',
                                      'repeat_line', 'drop_line']),
                     st.floats(min_value=0.0, max_value=0.999), payload)
    return st.lists(edit, min_size=1, max_size=6).map(lambda edits: _apply(valid, edits))


def files_for(valid):
    # type: (bytes) -> st.SearchStrategy
    """Arbitrary bytes, arbitrary text, or a mutation of valid (mostly)."""
    return st.one_of(st.binary(max_size=400), st.text(max_size=200).map(lambda text: text.encode('utf-8')),
                     mutations_of(valid), mutations_of(valid), mutations_of(valid))


def assert_reader_error(error, path, needs_line=False):
    """error is the reader's own, one line, naming path (and a line as path:N: when needs_line)."""
    message = str(error)
    assert '\n' not in message, message
    assert path in message, message
    if needs_line:
        assert re.search(re.escape(path) + r':\d+: ', message), message
