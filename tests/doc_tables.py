"""The markdown tables of a text, to compare a doc's tables with what the script that makes them prints."""


def markdown_tables(text: str) -> list[str]:
    """Every markdown table of ``text``: each run of consecutive lines that start with '|', joined."""
    tables, current = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append("\n".join(current))
            current = []
    return tables
