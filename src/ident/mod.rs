//! Identification: ARX, output-error reduction, spectra and error bounds (in progress).
