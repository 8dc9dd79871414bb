"""Training, evaluation and baseline controllers for gtm_gym (``pip install gtm-gym[train]``)."""
