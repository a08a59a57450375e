#!/usr/bin/env python3
"""No function in src/ is longer than a limit (80 lines: tests/CMakeLists.txt).

A function's length is its lines from the first line of its signature (its template line, if any)
to its closing brace. Lambdas count as part of the function they are written in. The sources are
read by a small C++ lexer: comments, string and character literals (raw strings too) and
preprocessor lines are blanked first, so their braces do not count; then every brace is matched.
A brace at namespace or class scope opens a function body when the text before it, back to the
last ';', '{' or '}', has a parameter list and no '=' (an initializer); a constructor's member
initializers ('a_{x}') are read as part of its signature.

Usage: check_function_length.py SOURCE_DIR [--limit N] [--list] [--self-test]
Exits 1 and names every function over the limit. --list prints every function's length too.
--self-test plants a long function and a few look-alikes in a copy of one source and checks that
exactly the long function is caught.
"""
import pathlib
import re
import shutil
import sys
import tempfile

# Files left out, each with its reason (none today).
EXEMPT = set()
IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
CLASS_KEYS = {"class", "struct", "union", "enum"}


def blank(text: str) -> str:
    """The text with comments, literals and preprocessor lines replaced by spaces (newlines kept)."""
    out = list(text)
    i, n = 0, len(text)
    line_start = True

    def wipe(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if line_start and c == "#":
            j = i
            while j < n and text[j] != "\n":  # a directive, with its backslash continuations
                if text[j] == "\\" and j + 1 < n and text[j + 1] == "\n":
                    j += 1
                j += 1
            wipe(i, j)
            i = j
            continue
        if c == "\n":
            line_start = True
            i += 1
            continue
        if not c.isspace():
            line_start = False
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            wipe(i, j)
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            wipe(i, j)
            i = j
        elif c == "R" and i + 1 < n and text[i + 1] == '"' and (i == 0 or not (text[i - 1].isalnum() or
                                                                              text[i - 1] == "_")) or (
                c in "uUL8" and re.match(r'(u8|u|U|L)R"', text[i:i + 4]) and
                (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_"))):
            q = text.index('"', i)
            p = text.index("(", q)
            end = ")" + text[q + 1:p] + '"'
            j = text.find(end, p)
            j = n if j < 0 else j + len(end)
            wipe(i, j)
            i = j
        elif c == '"' or (c == "'" and not (i > 0 and text[i - 1].isalnum() and i + 1 < n and
                                            text[i + 1].isalnum())):  # 1'000 is a digit separator
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            wipe(i, j + 1)
            i = j + 1
        else:
            i += 1
    return "".join(out)


def top_level(head: str):
    """The head's characters at parenthesis, bracket and angle-free depth 0 (a rough cut)."""
    depth, kept = 0, []
    for ch in head:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif depth == 0:
            kept.append(ch)
    return "".join(kept)


def classify(head: str) -> str:
    """'scope' (namespace, class, enum, extern), 'function', or 'other' (an initializer)."""
    words = IDENT.findall(head)
    body = re.sub(r"^\s*template\s*<.*?>\s*(?=[A-Za-z_])", "", head, flags=re.S)
    first = IDENT.match(body.strip())
    if words and words[0] in {"namespace", "extern"}:
        return "scope"
    if first and first.group(0) in CLASS_KEYS and "(" not in head:  # not 'struct stat f(...)'
        return "scope"
    flat = top_level(head).replace("operator=", "operator").replace("==", "").replace("!=", "")
    flat = re.sub(r"[<>]=", "", flat)
    if "(" in head and "=" not in flat:
        return "function"
    return "other"


def name_of(head: str) -> str:
    m = re.search(r"((?:[A-Za-z_][A-Za-z_0-9]*\s*::\s*)*~?(?:operator\s*(?:\(\)|[^\sA-Za-z_(]+|[A-Za-z_]\w*)"
                  r"|[A-Za-z_][A-Za-z_0-9]*))\s*\(", head)
    while m and m.group(1).split("::")[-1].strip() in {"alignas", "decltype", "__attribute__", "noexcept"}:
        m = re.search(r"((?:[A-Za-z_]\w*\s*::\s*)*~?[A-Za-z_]\w*)\s*\(", head[m.end():])
    return re.sub(r"\s+", "", m.group(1)) if m else head.strip()[:40]


def in_initializers(head: str) -> bool:
    """Whether the head is a constructor's signature that has reached its member initializers."""
    depth = 0
    closed = False
    for k, ch in enumerate(head):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            closed = closed or depth == 0
        elif ch == ":" and depth == 0 and closed:
            if head[k - 1:k] != ":" and head[k + 1:k + 2] != ":":
                return True
    return False


def functions(text: str):
    """(name, first line, last line) of every function defined at namespace or class scope."""
    code = blank(text)
    found = []
    stack = []  # one entry per open brace: 'scope', 'function', 'other' or 'init'
    head_start = 0
    fn_start = None
    i = 0
    while i < len(code):
        ch = code[i]
        at_scope = all(s == "scope" for s in stack)
        if ch == "{":
            if at_scope:
                head = code[head_start:i]
                kind = classify(head)
                before = head.rstrip()
                if kind == "function" and in_initializers(head) and before and (
                        before[-1].isalnum() or before[-1] in "_>"):
                    kind = "init"  # a member's braced initializer: the signature goes on
                elif kind == "function":
                    offset = len(head) - len(head.lstrip())
                    fn_start = (name_of(head), code.count("\n", 0, head_start + offset) + 1)
                stack.append(kind)
                if kind == "scope":
                    head_start = i + 1
            else:
                stack.append("inner")
        elif ch == "}":
            kind = stack.pop() if stack else "scope"
            if kind == "function" and fn_start is not None:
                found.append((fn_start[0], fn_start[1], code.count("\n", 0, i) + 1))
                fn_start = None
            if kind != "init" and all(s == "scope" for s in stack):
                head_start = i + 1
        elif ch == ";" and at_scope:
            head_start = i + 1
        i += 1
    return found


def long_functions(root: pathlib.Path, limit: int, listing=False):
    over = []
    for path in sorted((root / "src").rglob("*.cc")) + sorted((root / "src").rglob("*.hpp")):
        if path.relative_to(root).as_posix() in EXEMPT:
            continue
        for name, first, last in functions(path.read_text()):
            length = last - first + 1
            where = f"{path.relative_to(root)}:{first}"
            if listing:
                print(f"{length:5d}  {where}  {name}")
            if length > limit:
                over.append(f"{where}: {name} is {length} lines (limit {limit})")
    return over


PLANTED = """
namespace planted {
struct Holder {
  Holder(int a) : a_{a}, b_(a) {
    const char* s = "}}}";
    const char c = '{';
    const char* raw = R"x( { )x";
  }
  int a_, b_;
};
const int kTable[] = {1, 2, 3};
int planted_long(int x) {
%s  return x;
}
int planted_short(int x) {
%s  return x;
}
}  // namespace planted
"""


def self_test(root: pathlib.Path, limit: int) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        copy = pathlib.Path(tmp)
        shutil.copytree(root / "src", copy / "src")
        target = copy / "src" / "core" / "rules.cc"
        long_body = "  x += 1;  // {\n" * (limit - 2)  # limit + 1 lines in all
        short_body = "  x += 1;\n" * (limit - 3)  # limit lines: allowed
        target.write_text(target.read_text() + PLANTED % (long_body, short_body))
        over = long_functions(copy, limit)
        caught = [v for v in over if "rules.cc" in v]
        if len(caught) != 1 or "planted::planted_long" not in caught[0] and "planted_long" not in caught[0]:
            print("self-test: expected exactly planted_long over the limit, got:", caught)
            return 1
        names = {name for name, _, _ in functions(target.read_text())}
        if not {"Holder", "planted_long", "planted_short"} <= names:
            print("self-test: the planted functions were not all found:", sorted(names))
            return 1
    print("self-test: the planted long function was caught, and only it")
    return 0


def main() -> int:
    args = sys.argv[1:]
    root = pathlib.Path(args[0]).resolve()
    limit = int(args[args.index("--limit") + 1]) if "--limit" in args else 80
    if "--self-test" in args:
        return self_test(root, limit)
    over = long_functions(root, limit, listing="--list" in args)
    for v in over:
        print(v)
    print(f"{len(over)} function(s) in src/ are longer than {limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
