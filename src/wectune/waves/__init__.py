"""Sea records: readers, quality control, spectra and statistics, synthetic seas, excitation force.

Public interface::

    from wectune.waves import SeaRecord, load_record, sea_state_statistics, excitation_force
"""
from wectune.waves.builtins import BUILTIN_NAMES, PAPER_TABLE, builtin, standin
from wectune.waves.force import excitation_force, excitation_force_array, resample
from wectune.waves.qc import DEFAULT_QC, QCSettings
from wectune.waves.record import QualityEntry, QualityLog, SeaRecord
from wectune.waves.specs import load_record
from wectune.waves.spectra import (DEFAULT_WELCH, WelchSettings, sea_state_statistics, spectrum,
                                   spectrum_statistics,
                                   statistics_from_density, welch_spectrum)
from wectune.waves.synthetic import (bimodal_density, jonswap_density, pierson_moskowitz_density,
                                     realise, regular_wave, two_wave)

__all__ = [
    "BUILTIN_NAMES", "PAPER_TABLE", "builtin", "standin",
    "excitation_force", "excitation_force_array", "resample",
    "DEFAULT_QC", "QCSettings", "QualityEntry", "QualityLog", "SeaRecord", "load_record",
    "DEFAULT_WELCH", "WelchSettings", "sea_state_statistics", "spectrum", "spectrum_statistics",
    "statistics_from_density", "welch_spectrum",
    "bimodal_density", "jonswap_density", "pierson_moskowitz_density", "realise",
    "regular_wave", "two_wave",
    "list_records", "split_blocks", "load_file",
]


def __getattr__(name):
    # the file readers import netCDF4/xarray lazily so that builtins load fast
    if name in ("list_records", "split_blocks", "load_file"):
        from wectune.waves import readers

        return getattr(readers, name)
    raise AttributeError(name)
