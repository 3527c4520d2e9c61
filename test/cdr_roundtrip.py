# Copyright 2026 The hilbert_coverage_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
CDR round trips and typestore walks that the runtime message tests share.

Imported as `cdr_roundtrip` from the test modules, as node_harness is.
"""

from hilbert_coverage_ros.runtime import cdr, msgs
from rosbags.interfaces import Nodetype


def roundtrip(msg):
    """Serialize to CDR and back, as a bag reader sees the message."""
    return cdr.deserialize_cdr(cdr.serialize_cdr(msg), msgs.type_name(msg))


def as_typestore(msg):
    """Return msg as a rosbags typestore message, whichever backend built it."""
    if isinstance(getattr(type(msg), '__msgtype__', None), str):
        return msg
    return roundtrip(msg)


def leaves(msg, name, path=''):
    """Yield (field path, base type, value) of every non-message value, walking the typestore."""
    for field, (kind, detail) in msgs.TYPESTORE.fielddefs[name][1]:
        value, where = getattr(msg, field), f'{path}.{field}'
        if kind == Nodetype.NAME:
            yield from leaves(value, detail, where)
        elif kind == Nodetype.BASE:
            yield where, detail[0], value
        elif detail[0][0] == Nodetype.NAME:
            for i, item in enumerate(value):
                yield from leaves(item, detail[0][1], f'{where}[{i}]')
        else:
            yield where, detail[0][1][0] + '[]', value
