"""Site assessment from a sweep store: resource and yield in the units a developer reports
(:mod:`wectune.site.assessment`: IEC TS 62600-100 style matrices, mean power, annual energy,
PTO rating; :mod:`wectune.site.report`: heat maps and an HTML page)."""
from wectune.site.assessment import assess, read_site_records, site_assessment

__all__ = ["assess", "read_site_records", "site_assessment"]
