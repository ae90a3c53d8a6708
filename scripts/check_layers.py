#!/usr/bin/env python3
"""The layer diagram is the include graph: fails on an #include that crosses a layer the CMake link lists forbid.

Reads every csrc/**/CMakeLists.txt for the libraries it declares (fslam_add_library, fslam_add_header_library,
fslam_add_cuda_kernels, add_library + target_link_libraries) and their DEPS / PRIVATE_DEPS, assigns every file
under csrc/ and include/fslam/ to the library that owns it, and checks each `#include "fslam/..."`:

- a source (.cpp/.cu) of library A may include the headers of A and of every library A links, directly or
  through a public dependency of one it links;
- a public header of A may include only those of A and of what A links publicly (DEPS): a header that names a
  private dependency would hand it to every includer.

A header include/fslam/L/x.h belongs to the library with csrc/L/x.cpp (or x.cu) among its sources, else to the one
that lists it among its HEADERS, else to fslam_L. The headers of include/fslam/util/ belong to no library: every
layer may use them, and they may include nothing of fslam outside util/.

  scripts/check_layers.py [ROOT]     exit status 1 and one line per violation, 0 when the graph is clean
"""

import os
import re
import sys

ROOT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
KEYWORDS = {"SOURCES", "DEPS", "PRIVATE_DEPS", "HEADERS", "NAME", "DIRECTORY", "LIBRARY", "DEFINE", "WITHOUT_TORCH"}
INCLUDE = re.compile(r'^\s*#\s*include\s*"(fslam/[^"]+)"', re.M)
FREE_LAYERS = {"util"}


def calls(text, name):
    """The argument lists of every call of `name(...)` in a CMake file, comments removed, split into words."""
    text = re.sub(r"#[^\n]*", "", text)
    for match in re.finditer(r"\b%s\s*\(([^)]*)\)" % re.escape(name), text):
        yield match.group(1).split()


def sections(words):
    """{KEYWORD: [words after it]} of a cmake_parse_arguments-style argument list."""
    out, key = {}, None
    for word in words:
        if word in KEYWORDS:
            key = word
            out.setdefault(key, [])
        elif key is not None:
            out[key].append(word)
    return out


class Library:
    def __init__(self, name, directory):
        self.name, self.directory = name, directory  # directory: the layer's csrc/ folder
        self.sources, self.headers, self.deps, self.private_deps, self.generated = [], [], [], [], []


def read_libraries():
    libraries = {}
    for directory, _, files in os.walk(os.path.join(ROOT, "csrc")):
        if "CMakeLists.txt" not in files:
            continue
        text = open(os.path.join(directory, "CMakeLists.txt")).read()
        rel = os.path.relpath(directory, ROOT)
        for kind in ("fslam_add_library", "fslam_add_header_library"):
            for words in calls(text, kind):
                args = sections(words)
                directory_of = os.path.join("csrc", args["DIRECTORY"][0]) if "DIRECTORY" in args else rel
                library = libraries.setdefault(args["NAME"][0], Library(args["NAME"][0], directory_of))
                library.sources += [os.path.join(rel, s) for s in args.get("SOURCES", [])]
                library.headers += args.get("HEADERS", [])
                library.deps += args.get("DEPS", [])
                library.private_deps += args.get("PRIVATE_DEPS", [])
        for words in calls(text, "fslam_add_cuda_kernels"):
            args = sections(words)
            libraries[args["LIBRARY"][0]].sources += [os.path.join(rel, s) for s in args.get("SOURCES", [])]
        for words in calls(text, "add_library"):
            if words[0] in libraries or words[1] not in ("STATIC", "SHARED", "OBJECT"):
                continue
            library = libraries.setdefault(words[0], Library(words[0], rel))
            library.sources += [os.path.join(rel, s) for s in words[2:]]
        for words in calls(text, "add_executable"):  # programs: their sources, their link list
            program = libraries.setdefault(words[0], Library(words[0], rel))
            program.sources += [os.path.join(rel, s) for s in words[1:] if s.endswith((".cpp", ".cu"))]
        for words in calls(text, "target_sources"):  # sources added to a target after its declaration
            if words[0] in libraries:
                libraries[words[0]].sources += [os.path.join(rel, s) for s in words[1:] if s.endswith((".cpp", ".cu"))]
        for words in calls(text, "configure_file"):  # generated headers: fslam/x.h for the targets beside them
            match = re.search(r"/generated/(fslam/.+\.h)$", words[1])
            if match:
                for library in libraries.values():
                    if library.directory == rel:
                        library.generated.append(match.group(1))
        for words in calls(text, "target_link_libraries"):
            if words[0] not in libraries:
                continue
            visibility = "PUBLIC"
            for word in words[1:]:
                if word in ("PUBLIC", "PRIVATE", "INTERFACE"):
                    visibility = word
                elif visibility == "PRIVATE":
                    libraries[words[0]].private_deps.append(word)
                else:
                    libraries[words[0]].deps.append(word)
    return libraries


def owners(libraries):
    """{repository-relative path: library name} for every source and header of fslam."""
    owner = {}
    for library in libraries.values():
        for source in library.sources:
            owner[source] = library.name
            layer_dir = os.path.relpath(os.path.splitext(source)[0], "csrc")
            if not source.endswith("_main.cpp"):  # a program's main has no header
                owner.setdefault(os.path.join("include", "fslam", layer_dir + ".h"), library.name)
        for header in library.headers:
            owner[os.path.join("include", "fslam", os.path.relpath(library.directory, "csrc"), header)] = library.name
    for base in ("include/fslam", "csrc"):
        for directory, _, files in os.walk(os.path.join(ROOT, base)):
            for name in files:
                if not name.endswith((".h", ".cpp", ".cu", ".cuh")):
                    continue
                path = os.path.relpath(os.path.join(directory, name), ROOT)
                layer = path.split(os.sep)[2] if base == "include/fslam" else path.split(os.sep)[1]
                if path in owner or layer in FREE_LAYERS:
                    continue
                default = "fslam_" + layer
                if default in libraries:
                    owner[path] = default
    return owner


def reachable(libraries, name, public_only):
    """The libraries whose headers `name`'s files may include."""
    library = libraries[name]
    seen, todo = {name}, list(library.deps) + ([] if public_only else list(library.private_deps))
    while todo:
        dep = todo.pop()
        if dep in seen or dep not in libraries:
            continue
        seen.add(dep)
        todo += libraries[dep].deps
    return seen


def main():
    libraries = read_libraries()
    owner = owners(libraries)
    problems = []
    for path, name in sorted(owner.items()):
        full = os.path.join(ROOT, path)
        if not os.path.exists(full):
            if path.endswith((".cpp", ".cu")):
                problems.append("%s: listed in %s's sources but missing" % (path, name))
            continue
        allowed = reachable(libraries, name, public_only=path.startswith("include"))
        for line_number, line in enumerate(open(full, encoding="utf-8"), 1):
            match = INCLUDE.match(line)
            if not match:
                continue
            target = os.path.join("include", match.group(1))
            if target.split(os.sep)[2] in FREE_LAYERS or match.group(1) in libraries[name].generated:
                continue
            target_owner = owner.get(target)
            if target_owner is None:
                problems.append("%s:%d: includes %s, which no library owns" % (path, line_number, match.group(1)))
            elif target_owner not in allowed:
                via = "link publicly" if path.startswith("include") else "link"
                problems.append(
                    "%s:%d: %s includes %s of %s, which %s does not %s"
                    % (path, line_number, name, match.group(1), target_owner, name, via)
                )
    for directory, _, files in os.walk(os.path.join(ROOT, "include", "fslam", "util")):
        for name in files:
            path = os.path.relpath(os.path.join(directory, name), ROOT)
            for line_number, line in enumerate(open(os.path.join(ROOT, path), encoding="utf-8"), 1):
                match = INCLUDE.match(line)
                if match and match.group(1).split("/")[1] not in FREE_LAYERS:
                    problems.append(
                        "%s:%d: util/ includes %s: util/ may include only util/" % (path, line_number, match.group(1))
                    )
    for problem in problems:
        print(problem)
    checked = len([p for p in owner if os.path.exists(os.path.join(ROOT, p))])
    print(
        "check_layers: %d files of %d libraries, %d violation(s)" % (checked, len(libraries), len(problems)),
        file=sys.stderr,
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
