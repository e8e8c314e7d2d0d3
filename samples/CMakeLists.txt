# The bundled samples are data; they are made by `p4d synth` (see samples/README.md and samples/regenerate.sh).
