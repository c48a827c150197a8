"""Puts a marked section into bench/RESULTS.md: the text between "<!-- NAME begin -->" and
"<!-- NAME end -->" (markers included) is replaced by SECTION_FILE's, or appended when absent.
Used by train_ranks.sh and train_memory.sh.
Usage: results_section.py NAME SECTION_FILE RESULTS.md"""
import re
import sys

name, section_file, path = sys.argv[1:4]
sec = open(section_file).read()
text = open(path).read()
pat = re.compile(rf"<!-- {re.escape(name)} begin -->.*<!-- {re.escape(name)} end -->\n", re.S)
text = pat.sub(lambda m: sec, text) if pat.search(text) else text.rstrip("\n") + "\n\n" + sec
open(path, "w").write(text)
