"""One module per chart kind; each writes <base>.png and <base>.svg."""
