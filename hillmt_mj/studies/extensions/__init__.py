"""The extension study: the paper's named extensions on its grid."""
