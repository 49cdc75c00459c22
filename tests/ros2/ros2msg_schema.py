#!/usr/bin/env python3
"""Build the MCAP "ros2msg" schema text exactly as rosbag2 (Iron+/Jazzy) does:
rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp
(ros2/rosbag2 jazzy 64717ee802a29b15acdcecd36f3f8ef286ad18b8), get_full_text() for a non-service type:

  text(root) + for each dependency (std::set<std::string> order, depth first, each type once):
      "\n" + "=" * 80 + "\n" + "MSG: " + dep + "\n" + text(dep) [+ its own dependencies, recursively]

text() is the raw .msg file (comments included); dep is the type as the field names it, with the
package prefixed when unqualified ("pkg/Name", no "/msg/"). Dependencies are found with
MSG_FIELD_TYPE_REGEX = (?:^|\\n)\\s*([a-zA-Z0-9_/]+)(?:\\[[^\\]]*\\])?\\s+  minus PRIMITIVE_TYPES.

usage: ros2msg_schema.py MSG_ROOT pkg/msg/Name   (prints the schema text to stdout, no trailing newline added)
"""
import os
import re
import sys

FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
              'int32', 'uint32', 'int64', 'uint64', 'string'}
DELIM = '=' * 80 + '\n'


def read(root, type_name):
    m = re.match(r'^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$', type_name)
    with open(os.path.join(root, m.group(1), 'msg', m.group(2) + '.msg'), encoding='utf-8') as f:
        return m.group(1), f.read()


def deps(text, pkg):
    out = set()
    for m in FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVES:
            continue
        out.add(t if '/' in t else f'{pkg}/{t}')
    return sorted(out)  # std::set<std::string>: byte-wise lexicographic


def full_text(root, type_name):
    seen = set()

    def rec(name):
        pkg, text = read(root, name)
        result = text
        for d in deps(text, pkg):
            if d not in seen:
                seen.add(d)
                result += '\n' + DELIM + 'MSG: ' + d + '\n' + rec(d)
        return result
    return rec(type_name)


if __name__ == '__main__':
    sys.stdout.write(full_text(sys.argv[1], sys.argv[2]))
