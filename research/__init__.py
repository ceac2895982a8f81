"""Research scripts: the measurements behind docs/ and results/, run from the
repository root as ``python -m research.<script>`` (index: research/README.md).
Not part of the installed package."""
