#!/usr/bin/env python3
"""Exit 0 only if every given JUnit XML file exists, ran at least one test and has no failure."""
import sys
import xml.etree.ElementTree as ET


def main(paths):
    if not paths:
        print("check_test_results: no result file given")
        return 1
    bad = 0
    for path in paths:
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            print(f"check_test_results: {path}: {exc}")
            bad += 1
            continue
        suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
        tests = sum(int(s.get("tests", 0)) for s in suites)
        failures = sum(int(s.get("failures", 0)) + int(s.get("errors", 0)) for s in suites)
        if tests == 0 or failures:
            print(f"check_test_results: {path}: {tests} tests, {failures} failures/errors")
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
