#!/usr/bin/env python3
"""Count test cases in the JUnit XML files under a directory and print
'N passed, N failed' (skipped cases reported separately, never counted as passed).
Exit status: 0 only when at least one test ran and none failed or errored."""
import sys
import pathlib
import xml.etree.ElementTree as ET


def main(root: str) -> int:
    files = sorted(pathlib.Path(root).rglob("*.xml"))
    passed = failed = skipped = 0
    failed_names = []
    for f in files:
        try:
            tree = ET.parse(f)
        except ET.ParseError as e:
            failed += 1
            failed_names.append(f"{f.name}: unreadable result file ({e})")
            continue
        for case in tree.getroot().iter("testcase"):
            name = f"{case.get('classname', '?')}.{case.get('name', '?')}"
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                failed_names.append(name)
            elif case.find("skipped") is not None or case.get("status") == "notrun":
                skipped += 1
            else:
                passed += 1
    for n in failed_names:
        print(f"FAILED: {n}")
    line = f"{passed} passed, {failed} failed"
    if skipped:
        line += f", {skipped} skipped"
    print(line)
    if passed + failed == 0:
        print("no test results found under", root, file=sys.stderr)
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/swarm_teleop/test_results"))
