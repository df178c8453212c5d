//! render (todo)
