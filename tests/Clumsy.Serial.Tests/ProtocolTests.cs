namespace Clumsy.Serial.Tests;

public class ProtocolTests
{
    [Fact]
    public void Checksum_is_the_xor_of_the_body()
    {
        int expected = 0;
        foreach (char c in "S 12 600 -35")
        {
            expected ^= c;
        }

        Assert.Equal(expected, MotorProtocol.Checksum("S 12 600 -35"));
        Assert.Equal($"S 12 600 -35*{expected:X2}\n", MotorProtocol.Format(new MotorFrame(MotorFrameKind.SetPoint, 12, 600, -35)));
    }

    [Theory]
    [InlineData(MotorFrameKind.SetPoint, 0, 0, 0, 0)]
    [InlineData(MotorFrameKind.SetPoint, 65535, 10000, -3142, 0)]
    [InlineData(MotorFrameKind.SetPoint, 7, -10000, 3142, 0)]
    [InlineData(MotorFrameKind.Zero, 1, 0, 0, 0)]
    [InlineData(MotorFrameKind.KeepAlive, 999, 0, 0, 0)]
    [InlineData(MotorFrameKind.SetTimeout, 3, 0, 0, 250)]
    public void Every_frame_reads_back_as_written(MotorFrameKind kind, int seq, int speed, int angle, int timeout)
    {
        var frame = new MotorFrame(kind, seq, speed, angle, timeout);
        string line = MotorProtocol.Format(frame);
        Assert.EndsWith("\n", line, StringComparison.Ordinal);
        Assert.True(MotorProtocol.TryParse(line.AsSpan(0, line.Length - 1), out MotorFrame back, out string? error, out int readSeq), error);
        Assert.Equal(frame, back);
        Assert.Equal(seq, readSeq);
        Assert.True(MotorProtocol.TryParse(line.TrimEnd('\n') + "\r", out back, out _, out _)); // CR LF is accepted too
        Assert.Equal(frame, back);
    }

    [Theory]
    [InlineData("S 1 100 0", MotorProtocol.ErrorSyntax)]                // no checksum
    [InlineData("S 1 100 0*", MotorProtocol.ErrorSyntax)]               // empty checksum
    [InlineData("S 1 100 0*G1", MotorProtocol.ErrorSyntax)]             // not hex
    [InlineData("S 1 100 0*001", MotorProtocol.ErrorSyntax)]            // three digits
    [InlineData("garbage", MotorProtocol.ErrorSyntax)]
    [InlineData("", MotorProtocol.ErrorSyntax)]
    public void Lines_without_a_well_formed_checksum_are_refused(string line, string reason)
    {
        Assert.False(MotorProtocol.TryParse(line, out _, out string? error, out int seq));
        Assert.Equal(reason, error);
        Assert.Equal(-1, seq);
    }

    [Fact]
    public void A_bad_checksum_is_refused_and_its_sequence_not_trusted()
    {
        string good = TestSupport.Frame("S 5 100 0").TrimEnd('\n');
        string flipped = "S 5 900 0" + good[^3..]; // one digit changed in transit
        Assert.False(MotorProtocol.TryParse(flipped, out _, out string? error, out int seq));
        Assert.Equal(MotorProtocol.ErrorChecksum, error);
        Assert.Equal(-1, seq);
        Assert.True(MotorProtocol.TryParse(good.ToLowerInvariant().Replace("s", "S", StringComparison.Ordinal), out _, out _, out _)); // lower-case hex digits are fine
    }

    [Theory]
    [InlineData("S 1 10001 0", MotorProtocol.ErrorRange, 1)]
    [InlineData("S 1 -10001 0", MotorProtocol.ErrorRange, 1)]
    [InlineData("S 1 0 3143", MotorProtocol.ErrorRange, 1)]
    [InlineData("S 2 0 -3143", MotorProtocol.ErrorRange, 2)]
    [InlineData("S 65536 0 0", MotorProtocol.ErrorRange, -1)]
    [InlineData("T 3 9", MotorProtocol.ErrorRange, 3)]
    [InlineData("T 3 60001", MotorProtocol.ErrorRange, 3)]
    [InlineData("S 1 100", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("S 1 100 0 0", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("S 1 +100 0", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("S 1 1.5 0", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("S 1  100 0", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("S x 100 0", MotorProtocol.ErrorSyntax, -1)]
    [InlineData("Z 1 0", MotorProtocol.ErrorSyntax, 1)]
    [InlineData("Q 1", MotorProtocol.ErrorUnknown, 1)]
    [InlineData("SS 1 0 0", MotorProtocol.ErrorSyntax, -1)]
    [InlineData("S 1 100 \t0", MotorProtocol.ErrorSyntax, -1)]
    public void Fields_out_of_syntax_or_range_are_refused(string body, string reason, int seq)
    {
        Assert.False(MotorProtocol.TryParse(TestSupport.Frame(body).TrimEnd('\n'), out _, out string? error, out int readSeq));
        Assert.Equal(reason, error);
        Assert.Equal(seq, readSeq);
    }

    [Fact]
    public void A_line_over_the_length_limit_is_refused()
    {
        string body = "S 1 100 0" + new string(' ', MotorProtocol.MaxLineLength);
        Assert.False(MotorProtocol.TryParse(TestSupport.Frame(body).TrimEnd('\n'), out _, out string? error, out _));
        Assert.Equal(MotorProtocol.ErrorLength, error);
    }

    [Fact]
    public void Format_refuses_values_the_wire_cannot_carry()
    {
        Assert.Throws<ArgumentOutOfRangeException>(() => MotorProtocol.Format(new MotorFrame(MotorFrameKind.SetPoint, 1, 10_001, 0)));
        Assert.Throws<ArgumentOutOfRangeException>(() => MotorProtocol.Format(new MotorFrame(MotorFrameKind.SetPoint, 1, 0, -3_143)));
        Assert.Throws<ArgumentOutOfRangeException>(() => MotorProtocol.Format(new MotorFrame(MotorFrameKind.Zero, 65_536)));
        Assert.Throws<ArgumentOutOfRangeException>(() => MotorProtocol.Format(new MotorFrame(MotorFrameKind.SetTimeout, 1, TimeoutMs: 5)));
    }

    [Fact]
    public void Replies_read_back()
    {
        Assert.True(MotorProtocol.TryParseReply(MotorProtocol.FormatAck(42).TrimEnd('\n'), out char kind, out int seq, out _));
        Assert.Equal(('A', 42), (kind, seq));
        Assert.True(MotorProtocol.TryParseReply(MotorProtocol.FormatError(-1, MotorProtocol.ErrorChecksum).TrimEnd('\n'), out kind, out seq, out string? reason));
        Assert.Equal(('E', -1, "checksum"), (kind, seq, reason));
        Assert.True(MotorProtocol.TryParseReply(MotorProtocol.FormatStopped("timeout").TrimEnd('\n'), out kind, out _, out reason));
        Assert.Equal(('X', "timeout"), (kind, reason));
    }
}
