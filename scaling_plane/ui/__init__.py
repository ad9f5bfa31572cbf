"""The Streamlit face of the model: the only part of the package that imports streamlit."""
