"""Configs of commands whose keys share a name with a config group of ``brsbench.conf``
(``brsbench-predict model=<path>``, where ``model`` is not the group of ``conf/model/``): they
compose from this folder alone."""
