"""``python -m footsim.cli COMMAND ...``: the footsim command without its installed script."""
from footsim.cli import main

main()
