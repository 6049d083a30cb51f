//! A bounds-checked reader of FlatBuffers tables, the binary format of `.tflite` files: enough
//! to walk a schema by field number (scalars, tables, vectors, strings) without generated code
//! or a dependency. Every offset is checked against the buffer, so a damaged file is an error
//! naming what was out of place, never a panic.
//!
//! The format: a table starts with a signed offset back to its vtable; the vtable lists, per
//! field number, the field's offset inside the table (0 when absent, when the schema's default
//! holds). Tables, vectors and strings are referred to by unsigned offsets from where the
//! reference is stored; a vector is its length, then its elements.

/// A read that fails on a malformed buffer, with what was wrong.
pub type Read<T> = std::result::Result<T, String>;

fn bytes<const N: usize>(buf: &[u8], at: usize) -> Read<[u8; N]> {
    at.checked_add(N)
        .and_then(|end| buf.get(at..end))
        .and_then(|b| b.try_into().ok())
        .ok_or_else(|| format!("a {N}-byte value at byte {at}, past the end ({} bytes)", buf.len()))
}

fn u16_at(buf: &[u8], at: usize) -> Read<u16> {
    bytes(buf, at).map(u16::from_le_bytes)
}

fn u32_at(buf: &[u8], at: usize) -> Read<u32> {
    bytes(buf, at).map(u32::from_le_bytes)
}

/// The position an unsigned offset stored at `at` points to.
fn follow(buf: &[u8], at: usize) -> Read<usize> {
    let to = at as u64 + u64::from(u32_at(buf, at)?);
    if to >= buf.len() as u64 {
        return Err(format!("an offset at byte {at} points past the end"));
    }
    Ok(to as usize)
}

/// The root table of a buffer.
pub fn root(buf: &[u8]) -> Read<Table<'_>> {
    Table::at(buf, follow(buf, 0)?)
}

/// A table: its fields by number.
#[derive(Clone, Copy, Debug)]
pub struct Table<'a> {
    buf: &'a [u8],
    pos: usize,
    vtable: usize,
    vtable_len: usize,
}

impl<'a> Table<'a> {
    fn at(buf: &'a [u8], pos: usize) -> Read<Table<'a>> {
        let back = i32::from_le_bytes(bytes(buf, pos)?);
        let vtable = pos as i64 - i64::from(back);
        if vtable < 0 || vtable as usize >= buf.len() {
            return Err(format!("the table at byte {pos} has its vtable outside the buffer"));
        }
        let vtable = vtable as usize;
        let vtable_len = usize::from(u16_at(buf, vtable)?);
        Ok(Table { buf, pos, vtable, vtable_len })
    }

    /// Where field `id` is stored, or `None` when the table leaves it at its default.
    fn field(&self, id: usize) -> Read<Option<usize>> {
        let entry = 4 + 2 * id;
        if entry + 2 > self.vtable_len {
            return Ok(None);
        }
        let off = usize::from(u16_at(self.buf, self.vtable + entry)?);
        Ok((off != 0).then_some(self.pos + off))
    }

    fn scalar<const N: usize>(&self, id: usize) -> Read<Option<[u8; N]>> {
        self.field(id)?.map(|at| bytes(self.buf, at)).transpose()
    }

    pub fn u8(&self, id: usize, default: u8) -> Read<u8> {
        Ok(self.scalar::<1>(id)?.map_or(default, |b| b[0]))
    }

    pub fn bool(&self, id: usize, default: bool) -> Read<bool> {
        Ok(self.scalar::<1>(id)?.map_or(default, |b| b[0] != 0))
    }

    pub fn i32(&self, id: usize, default: i32) -> Read<i32> {
        Ok(self.scalar(id)?.map_or(default, i32::from_le_bytes))
    }

    pub fn u32(&self, id: usize, default: u32) -> Read<u32> {
        Ok(self.scalar(id)?.map_or(default, u32::from_le_bytes))
    }

    pub fn u64(&self, id: usize, default: u64) -> Read<u64> {
        Ok(self.scalar(id)?.map_or(default, u64::from_le_bytes))
    }

    /// A sub-table (or a union's value).
    pub fn table(&self, id: usize) -> Read<Option<Table<'a>>> {
        self.field(id)?.map(|at| Table::at(self.buf, follow(self.buf, at)?)).transpose()
    }

    /// A vector, empty when absent.
    pub fn vector(&self, id: usize) -> Read<Vector<'a>> {
        let Some(at) = self.field(id)? else { return Ok(Vector { buf: self.buf, start: 0, len: 0 }) };
        let pos = follow(self.buf, at)?;
        let len = u32_at(self.buf, pos)? as usize;
        Ok(Vector { buf: self.buf, start: pos + 4, len })
    }

    /// A string (lossily decoded), empty when absent.
    pub fn string(&self, id: usize) -> Read<String> {
        Ok(String::from_utf8_lossy(self.vector(id)?.bytes(1)?).into_owned())
    }
}

/// A vector's elements.
#[derive(Clone, Copy, Debug)]
pub struct Vector<'a> {
    buf: &'a [u8],
    start: usize,
    len: usize,
}

impl<'a> Vector<'a> {
    pub fn len(&self) -> usize {
        self.len
    }

    /// The raw bytes of the elements, each `size` bytes long.
    pub fn bytes(&self, size: usize) -> Read<&'a [u8]> {
        self.len
            .checked_mul(size)
            .and_then(|n| self.start.checked_add(n))
            .and_then(|end| self.buf.get(self.start..end))
            .ok_or_else(|| {
                format!("a vector of {} elements at byte {} runs past the end", self.len, self.start)
            })
    }

    pub fn i32s(&self) -> Read<Vec<i32>> {
        Ok(self.bytes(4)?.chunks_exact(4).map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
    }

    /// Element `i` of a vector of tables.
    pub fn table(&self, i: usize) -> Read<Table<'a>> {
        if i >= self.len {
            return Err(format!("element {i} of a vector of {}", self.len));
        }
        Table::at(self.buf, follow(self.buf, self.start + 4 * i)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A buffer by hand: root offset, a vtable of two fields, a table with an i32 and a vector.
    fn sample() -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(12u32.to_le_bytes()); // 0: the root table is at 12
        // 4: vtable: its length 8, the table's 12, field 0 at +4, field 1 at +8
        b.extend([8u16, 12, 4, 8].iter().flat_map(|v| v.to_le_bytes()));
        b.extend(8i32.to_le_bytes()); // 12: back to the vtable at 4
        b.extend((-7i32).to_le_bytes()); // 16: field 0
        b.extend(4u32.to_le_bytes()); // 20: field 1, the vector at 24
        b.extend(2u32.to_le_bytes()); // 24: two elements
        b.extend(5i32.to_le_bytes());
        b.extend(6i32.to_le_bytes());
        b
    }

    #[test]
    fn reads_fields_by_number_with_defaults_for_the_absent_ones() {
        let b = sample();
        let t = root(&b).unwrap();
        assert_eq!(t.i32(0, 0).unwrap(), -7);
        assert_eq!(t.vector(1).unwrap().i32s().unwrap(), [5, 6]);
        assert_eq!(t.i32(2, 42).unwrap(), 42, "a field past the vtable is at its default");
        assert_eq!(t.vector(3).unwrap().len(), 0);
    }

    #[test]
    fn a_truncated_buffer_is_an_error_not_a_panic() {
        let b = sample();
        for cut in 0..b.len() {
            let short = &b[..cut];
            let read = root(short).and_then(|t| Ok((t.i32(0, 0)?, t.vector(1)?.i32s()?)));
            assert!(read.is_err(), "{cut} bytes: {read:?}");
        }
    }
}
