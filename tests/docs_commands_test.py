#!/usr/bin/env python3
"""Every coni command shown in README.md and docs/*.md, run as a dry run: its words with --help
appended, so that the parser checks each subcommand, option and option value against what the
program really accepts (an unknown option or a missing value is an error even beside --help),
without flying anything. Every scripts/NAME mentioned must exist and be executable.
Usage: docs_commands_test.py CONI SOURCE_DIR"""
import os
import re
import shlex
import subprocess
import sys

coni, source = sys.argv[1], sys.argv[2]
pages = [os.path.join(source, "README.md")] + sorted(
    os.path.join(source, "docs", name) for name in os.listdir(os.path.join(source, "docs")) if name.endswith(".md"))

def commands(text):
    """(line number, command text) of each `coni ...` in code spans and code blocks."""
    found = []
    in_block = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.strip().startswith("```"):
            in_block = not in_block
            continue
        pieces = [line] if in_block else re.findall(r"`([^`]+)`", line)
        for piece in pieces:
            piece = piece.strip()
            match = re.match(r"^(?:\$ )?(?:build/cli/|\./)?coni (.*)$", piece)
            if match:
                found.append((number, match.group(1)))
    return found

def words(command):
    # Placeholders in docs: [optional parts], A | B alternatives, "..." for more of the same.
    command = re.sub(r"\[[^\]]*\]", " ", command)
    command = re.sub(r"\([^)]*\|[^)]*\)", " ", command)
    command = command.split("#")[0].replace("...", " ").replace("…", " ")
    try:
        return shlex.split(command)
    except ValueError:
        return command.split()

def help_of(argv):
    """The help text of the (sub)subcommand that argv starts with, and how many words name it."""
    for count in (2, 1):
        if len(argv) >= count and all(re.fullmatch(r"[a-z][a-z-]*", word) for word in argv[:count]):
            result = subprocess.run([coni] + argv[:count] + ["--help"], capture_output=True, text=True)
            if result.returncode == 0 and result.stdout.startswith("usage:"):
                return result.stdout, count
    return None, 0

failures = 0
checked = 0
for page in pages:
    text = open(page, encoding="utf-8").read()
    relative = os.path.relpath(page, source)
    for script in sorted(set(re.findall(r"\bscripts/[A-Za-z0-9_.-]+", text))):
        path = os.path.join(source, script)
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            print(f"FAIL: {relative}: {script} does not exist or is not executable")
            failures += 1
    for number, command in commands(text):
        argv = words(command)
        if not argv or argv[0] == "SUBCOMMAND":  # the generic "coni SUBCOMMAND --help"
            continue
        checked += 1
        where = f"{relative}:{number}: coni {command}"
        if argv[0] in ("--help", "-h"):
            continue
        help_text, count = help_of(argv)
        if help_text is None:
            print(f"FAIL: {where}: no such subcommand")
            failures += 1
            continue
        options = set(re.findall(r"^\s+(--?[A-Za-z][\w-]*)", help_text, re.MULTILINE))
        for word in argv[count:]:
            option = word.split("=")[0]
            if re.fullmatch(r"--[A-Za-z]", option):  # the parser takes -v and --v alike
                option = option[1:]
            if re.fullmatch(r"--?[A-Za-z][\w-]*", option) and option not in options:
                print(f"FAIL: {where}: '{option}' is not an option of coni {' '.join(argv[:count])}")
                failures += 1
        # A whole command (no elided parts) must also parse: values where values belong.
        if "..." not in command and "…" not in command:
            result = subprocess.run([coni] + argv + ["--help"], capture_output=True, text=True)
            if result.returncode != 0:
                print(f"FAIL: {where}: exit {result.returncode}: {result.stderr.strip()}")
                failures += 1

# Every config key a page names in backticks (`motion.speed_mps`, `controller.beta.hold_s=2`)
# is a key the program declares: the keys and their ranges come from the configs' visit(),
# which `coni sim-config` and `coni controller-config` print, each with its doc and range.
def declared_keys(argv):
    text = subprocess.run([coni] + argv, capture_output=True, text=True, check=True).stdout
    keys, stack = set(), []
    for line in text.splitlines():
        match = re.match(r"^( *)(?:- )?([A-Za-z_][\w]*):", line)
        if not match:
            continue
        depth = len(match.group(1)) // 2
        stack = stack[:depth] + [match.group(2)]
        keys.add(".".join(stack))
    return keys

simulator_keys = declared_keys(["sim-config", "--profile", "realistic"])
controller_keys = declared_keys(["controller-config"])
known = simulator_keys | controller_keys | {"controller." + key for key in controller_keys}
sections = {key.split(".")[0] for key in known if "." in key}
retired = {"estimate": "localisation"}  # sections renamed: the program refuses the old name
keys_checked = 0
for page in pages:
    relative = os.path.relpath(page, source)
    for number, line in enumerate(open(page, encoding="utf-8").read().splitlines(), 1):
        for token in re.findall(r"`([A-Za-z_][\w.]*\.[A-Za-z_][\w]*)(?:=[^`]*)?`", line):
            if token.split(".")[0] in retired:
                print(f"FAIL: {relative}:{number}: `{token}`: {token.split('.')[0]} is renamed to {retired[token.split('.')[0]]}")
                failures += 1
                continue
            if token.split(".")[0] not in sections or re.search(r"\.(hpp|cpp|md|yaml|csv|html|json|py|sh)$", token):
                continue
            keys_checked += 1
            if token not in known:
                print(f"FAIL: {relative}:{number}: `{token}` is no key of coni sim-config or controller-config")
                failures += 1
print(f"{keys_checked} config keys checked against the declarations")
print(f"{checked} commands checked in {len(pages)} pages, {failures} failures")
sys.exit(1 if failures else 0)
