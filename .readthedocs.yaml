# The documentation site on Read the Docs: the same build as the README's test command runs (warnings are errors),
# with intersphinx on (conf.py enables it when READTHEDOCS is set).
version: 2

build:
  os: ubuntu-24.04
  tools:
    python: "3.12"

python:
  install:
    - method: pip
      path: .
      extra_requirements:
        - docs

sphinx:
  configuration: docs/conf.py
  fail_on_warning: true
