#!/usr/bin/env python3
"""Lists the C++ functions (and lambdas, as part of their function) longer
than a limit, longest first: `scripts/long-functions.py [--limit N] [--top K] PATH...`.

A heuristic, not a parser: a function is a brace block that opens at nesting
depth 0 of a namespace or class (so a lambda counts towards the function it
sits in) after a line that ends a parameter list. Namespace, class, struct,
enum and extern blocks are entered, not counted; initializer tables written as
`= {` are skipped, since declarative tables are allowed to be long. Comments,
strings and character literals are blanked before braces are counted.
Exit status 1 when some function is over the limit."""
import argparse
import os
import re
import sys

CONTAINER = re.compile(r'\b(namespace|class|struct|union|enum|extern\s+"C")\b[^;()]*$')


def blank(text):
    """Comments, strings and char literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            end = text.find(')' + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == '\\' else 1
            j = min(j + 1, n)
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        else:
            out.append(c); i += 1
    return ''.join(out)


def functions(path):
    text = blank(open(path, encoding='utf-8', errors='replace').read())
    found = []
    stack = []  # per open brace: 'container', 'skip' or ('func', name, line)
    line = 1
    head = ''  # text since the last ; { or } at the current level
    for c in text:
        if c == '\n':
            line += 1
        if c == '{':
            in_func = any(isinstance(s, tuple) or s == 'skip' for s in stack)
            h = ' '.join(head.split())
            if in_func:
                stack.append('inner')
            elif CONTAINER.search(h) and '(' not in h.split('{')[-1]:
                stack.append('container')
            elif re.search(r'=\s*$', h) or not re.search(r'\)[^()]*$', h):
                stack.append('skip')  # a table, an initializer, a brace-init
            else:
                m = re.findall(r'([A-Za-z_~][\w:<>~]*(?:operator\S+)?)\s*\(', h)
                name = m[0] if m else '?'
                stack.append(('func', name, line))
            head = ''
        elif c == '}':
            if stack:
                top = stack.pop()
                if isinstance(top, tuple):
                    found.append((line - top[2] + 1, top[1], path, top[2]))
            head = ''
        elif c == ';':
            head = ''
        else:
            head += c
    return found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--limit', type=int, default=80)
    ap.add_argument('--top', type=int, default=0, help='also list the K longest, whatever their length')
    ap.add_argument('paths', nargs='+')
    a = ap.parse_args()
    files = []
    for p in a.paths:
        if os.path.isdir(p):
            for root, _, names in os.walk(p):
                files += [os.path.join(root, f) for f in names if f.endswith(('.cpp', '.h', '.cc', '.hpp'))]
        else:
            files.append(p)
    all_funcs = sorted((f for path in sorted(files) for f in functions(path)), reverse=True)
    over = [f for f in all_funcs if f[0] > a.limit]
    for length, name, path, first in (all_funcs[:a.top] if a.top else over):
        print(f'{length:5d}  {path}:{first}  {name}')
    if a.top:
        print(f'-- {len(over)} function(s) over {a.limit} lines')
    return 1 if over else 0


if __name__ == '__main__':
    sys.exit(main())
