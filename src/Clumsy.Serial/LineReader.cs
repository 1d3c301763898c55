using System.Text;

namespace Clumsy.Serial;

/// <summary>Splits a byte stream into lines at <c>\n</c>; a line longer than the limit is returned as too long, whole.</summary>
/// <remarks>One thread reads it.</remarks>
internal sealed class LineReader(Stream stream, int maxLength)
{
    private readonly byte[] _buffer = new byte[512];
    private readonly StringBuilder _line = new();
    private int _next;
    private int _end;
    private bool _overflow;

    /// <summary>Reads the next line (without <c>\n</c>; bytes taken as Latin-1 characters).</summary>
    /// <param name="line">The line; empty when it was too long.</param>
    /// <param name="tooLong">Whether it was longer than the limit.</param>
    /// <returns>False at the end of the stream.</returns>
    public bool TryReadLine(out string line, out bool tooLong)
    {
        while (true)
        {
            while (_next < _end)
            {
                byte b = _buffer[_next++];
                if (b == (byte)'\n')
                {
                    tooLong = _overflow;
                    line = _overflow ? string.Empty : _line.ToString();
                    _line.Clear();
                    _overflow = false;
                    return true;
                }

                // One more than the limit is kept for a trailing '\r'.
                if (_line.Length <= maxLength)
                {
                    _line.Append((char)b);
                }
                else
                {
                    _overflow = true;
                }
            }

            _next = 0;
            _end = stream.Read(_buffer, 0, _buffer.Length);
            if (_end <= 0)
            {
                _end = 0;
                line = string.Empty;
                tooLong = false;
                return false;
            }
        }
    }
}
