#!/usr/bin/env python3
"""RIHS01 (REP 2011) type hashes for ROS 2 .msg / .srv files, stdlib only.

Re-implements, for the .msg/.srv route, what rosidl does at build time:
  rosidl_adapter (msg -> idl: field types, char->uint8, byte->octet, empty struct member)
  rosidl_parser.definition.Service (implicit _Request/_Response/_Event types)
  rosidl_generator_type_description (serialize_field_type, extract_full_type_description,
  calculate_type_hash)   -- ros2/rosidl, jazzy branch, commit 1d92ce395ca9afd9cba59a4af6323218b7025600

Usage:
  rihs01.py [-I DIR]... TYPE...           print "TYPE<TAB>RIHS01_..." (TYPE like std_msgs/msg/Header,
                                          sensor_msgs/msg/Image, example_interfaces/srv/AddTwoInts,
                                          example_interfaces/srv/AddTwoInts_Event)
  rihs01.py [-I DIR]... --json TYPE       print the hashed JSON text (defaults stripped)
  rihs01.py [-I DIR]... --verify FILE     FILE: lines "TYPE<TAB>RIHS01_...[<TAB>source...]";
                                          prints OK/MISMATCH/MISSING per line and a summary
DIR is a root holding <pkg>/msg/<Name>.msg and <pkg>/srv/<Name>.srv (default: ./msg next to
this script, then ./msg_all_jazzy).
"""
import hashlib
import json
import os
import re
import sys

# type_description_interfaces/msg/FieldType.msg ids (rosidl_generator_type_description
# FIELD_TYPE_NAME_TO_ID); .msg primitive -> idl -> id
PRIMITIVE_ID = {
    'int8': 2, 'uint8': 3, 'char': 3,      # rosidl_adapter maps .msg char to idl uint8
    'int16': 4, 'uint16': 5, 'int32': 6, 'uint32': 7, 'int64': 8, 'uint64': 9,
    'float32': 10, 'float64': 11,
    'bool': 15, 'byte': 16,                # byte -> octet -> FIELD_TYPE_BYTE
    'string': 17, 'wstring': 18,
}
NESTED = 1
BOUNDED_STRING, BOUNDED_WSTRING = 21, 22
ARRAY_OFFSET, BOUNDED_SEQ_OFFSET, UNBOUNDED_SEQ_OFFSET = 48, 96, 144
EMPTY_MEMBER = 'structure_needs_at_least_one_member'


class MsgError(Exception):
    pass


def field_type(type_string, package):
    """rosidl_adapter.parser.Type + rosidl_generator_type_description.serialize_field_type."""
    capacity, offset = 0, 0
    m = re.match(r'^(.*)\[(.*)\]$', type_string)
    if m:
        base, bound = m.group(1), m.group(2)
        if bound == '':
            offset = UNBOUNDED_SEQ_OFFSET
        elif bound.startswith('<='):
            offset, capacity = BOUNDED_SEQ_OFFSET, int(bound[2:])
        else:
            offset, capacity = ARRAY_OFFSET, int(bound)
    else:
        base = type_string
    string_capacity = 0
    nested = ''
    sm = re.match(r'^(w?string)<=(\d+)$', base)
    if sm:
        type_id = BOUNDED_STRING if sm.group(1) == 'string' else BOUNDED_WSTRING
        string_capacity = int(sm.group(2))
    elif base in PRIMITIVE_ID:
        type_id = PRIMITIVE_ID[base]
    else:
        type_id = NESTED
        parts = base.split('/')
        if len(parts) == 1:
            pkg, name = package, parts[0]
        elif len(parts) == 2:
            pkg, name = parts
        elif len(parts) == 3:
            pkg, name = parts[0], parts[2]
        else:
            raise MsgError(f'bad type {type_string!r}')
        nested = f'{pkg}/msg/{name}'
    return {'type_id': type_id + offset, 'capacity': capacity,
            'string_capacity': string_capacity, 'nested_type_name': nested}


def parse_fields(text, package):
    """Fields of a .msg text, in order (rosidl_adapter.parser.parse_message_string rules:
    text after the first '#' is a comment; a '=' after the type makes the line a constant)."""
    fields = []
    for raw in text.replace('\t', ' ').split('\n'):
        line = raw.rstrip()
        i = line.find('#')
        if i >= 0:
            line = line[:i]
        line = line.rstrip()
        if not line.strip():
            continue
        line = line.lstrip()
        type_string, _, rest = line.partition(' ')
        rest = rest.lstrip()
        if not rest:
            raise MsgError(f'bad line {raw!r}')
        if '=' in rest:
            continue  # constant: not part of the type description
        name, _, default = rest.partition(' ')
        fields.append({'name': name, 'type': field_type(type_string, package),
                       'default_value': default.strip()})
    if not fields:
        fields.append({'name': EMPTY_MEMBER, 'type': field_type('uint8', package),
                       'default_value': ''})
    return fields


class Store:
    def __init__(self, roots):
        self.roots = roots
        self.cache = {}

    def _read(self, pkg, sub, name, ext):
        for r in self.roots:
            p = os.path.join(r, pkg, sub, name + ext)
            if os.path.isfile(p):
                with open(p, encoding='utf-8') as f:
                    return f.read()
        raise MsgError(f'{pkg}/{sub}/{name}{ext} not found in {self.roots}')

    def individual(self, type_name):
        """IndividualTypeDescription dict {'type_name', 'fields'} for pkg/msg/X or the implicit
        pkg/srv/X, X_Request, X_Response, X_Event."""
        if type_name in self.cache:
            return self.cache[type_name]
        pkg, sub, name = type_name.split('/')
        if sub == 'msg':
            d = {'type_name': type_name, 'fields': parse_fields(self._read(pkg, 'msg', name, '.msg'), pkg)}
        elif sub == 'srv':
            base = re.sub(r'_(Request|Response|Event)$', '', name)
            text = self._read(pkg, 'srv', base, '.srv')
            req, resp = re.split(r'^---\s*$', text, maxsplit=1, flags=re.M)
            t = f'{pkg}/srv/{base}'

            def nested(n, tid=NESTED, cap=0):
                return {'type_id': tid, 'capacity': cap, 'string_capacity': 0, 'nested_type_name': n}
            parts = {
                t + '_Request': parse_fields(req, pkg),
                t + '_Response': parse_fields(resp, pkg),
                t + '_Event': [
                    {'name': 'info', 'type': nested('service_msgs/msg/ServiceEventInfo'), 'default_value': ''},
                    {'name': 'request', 'type': nested(t + '_Request', NESTED + BOUNDED_SEQ_OFFSET, 1), 'default_value': ''},
                    {'name': 'response', 'type': nested(t + '_Response', NESTED + BOUNDED_SEQ_OFFSET, 1), 'default_value': ''},
                ],
                t: [
                    {'name': 'request_message', 'type': nested(t + '_Request'), 'default_value': ''},
                    {'name': 'response_message', 'type': nested(t + '_Response'), 'default_value': ''},
                    {'name': 'event_message', 'type': nested(t + '_Event'), 'default_value': ''},
                ],
            }
            for k, v in parts.items():
                self.cache[k] = {'type_name': k, 'fields': v}
            d = self.cache[type_name]
        else:
            raise MsgError(f'unsupported interface kind in {type_name}')
        self.cache[type_name] = d
        return d

    def full(self, type_name):
        """extract_full_type_description: the type plus every type it references, transitively,
        sorted by type name."""
        top = self.individual(type_name)
        refs = set()
        queue = [f['type']['nested_type_name'] for f in top['fields'] if f['type']['nested_type_name']]
        while queue:
            t = queue.pop()
            if t not in refs:
                refs.add(t)
                queue.extend(f['type']['nested_type_name'] for f in self.individual(t)['fields']
                             if f['type']['nested_type_name'])
        return {'type_description': top,
                'referenced_type_descriptions': [self.individual(t) for t in sorted(refs)]}


def hashable_json(full_description):
    """calculate_type_hash: drop default_value, json.dumps with separators (', ', ': ')."""
    def strip(td):
        return {'type_name': td['type_name'],
                'fields': [{'name': f['name'], 'type': f['type']} for f in td['fields']]}
    d = {'type_description': strip(full_description['type_description']),
         'referenced_type_descriptions': [strip(t) for t in full_description['referenced_type_descriptions']]}
    return json.dumps(d, skipkeys=False, ensure_ascii=True, check_circular=True, allow_nan=False,
                      indent=None, separators=(', ', ': '), sort_keys=False)


def rihs01(store, type_name):
    return 'RIHS01_' + hashlib.sha256(hashable_json(store.full(type_name)).encode('utf-8')).hexdigest()


def user_data(type_hash):
    """USER_DATA QoS value an Iron+ rmw puts on each reader/writer
    (rmw_dds_common::encode_type_hash_for_user_data_qos)."""
    return f'typehash={type_hash};'


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    roots, mode, args = [], 'hash', []
    it = iter(argv)
    for a in it:
        if a == '-I':
            roots.append(next(it))
        elif a == '--json':
            mode = 'json'
        elif a == '--verify':
            mode = 'verify'
        else:
            args.append(a)
    if not roots:
        roots = [os.path.join(here, 'msg'), os.path.join(here, 'msg_all_jazzy')]
    store = Store(roots)
    if mode == 'json':
        for t in args:
            print(hashable_json(store.full(t)))
        return 0
    if mode == 'verify':
        ok = bad = missing = 0
        for fn in args:
            for line in open(fn, encoding='utf-8'):
                if not line.strip() or line.startswith('#'):
                    continue
                cols = line.rstrip('\n').split('\t')
                t, expected = cols[0], cols[1]
                try:
                    got = rihs01(store, t)
                except MsgError as e:
                    print(f'MISSING  {t}  ({e})')
                    missing += 1
                    continue
                if got == expected:
                    ok += 1
                    print(f'OK       {t}  {got}')
                else:
                    bad += 1
                    print(f'MISMATCH {t}  expected {expected} got {got}')
        print(f'{ok} passed, {bad} failed, {missing} skipped')
        return 1 if bad else 0
    for t in args:
        print(f'{t}\t{rihs01(store, t)}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
