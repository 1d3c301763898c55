using ClumsyCore;
using SerialVehicle;
using static Clumsy.Serial.Tests.TestSupport;

namespace Clumsy.Serial.Tests;

/// <summary>The adapter over a socket pair, the simulated controller on the other end.</summary>
public sealed class SerialMotorControllerTests : IDisposable
{
    private readonly StreamPair _link = new();
    private readonly SimulatedMotorController _sim;
    private readonly SerialMotorController _motor;

    public SerialMotorControllerTests()
    {
        _sim = new SimulatedMotorController(_link.Controller, new SimulatedMotorControllerOptions { Timeout = TimeSpan.FromSeconds(10) });
        _motor = new SerialMotorController(_link.Host);
    }

    public void Dispose()
    {
        _motor.Dispose();
        _sim.Dispose();
        _link.Dispose();
    }

    [Fact]
    public void Each_call_is_one_frame_in_order()
    {
        var lines = new List<string>();
        _sim.LineReceived += (_, e) =>
        {
            lock (lines)
            {
                lines.Add(e.Line);
            }
        };
        _motor.Command(600.4, -0.0354);
        _motor.KeepAlive(); // a frame went out since the last keep-alive: none needed
        _motor.KeepAlive();
        _motor.Zero();
        Assert.True(_sim.WaitUntil(s => s.Frames == 3, Patience));
        // LineReceived is raised after the state counts the frame (and after the reply): wait for the third line too.
        Assert.True(SpinWait.SpinUntil(() => { lock (lines) { return lines.Count == 3; } }, Patience), "the third line was not reported");
        lock (lines)
        {
            Assert.Equal([Frame("S 0 600 -35"), Frame("K 1"), Frame("Z 2")], lines.Select(l => l + "\n"));
        }

        Assert.Equal((3L, 1L, 2), (_motor.FramesSent, _motor.KeepAlivesSent, _motor.LastSequence));
        Assert.True(SpinWait.SpinUntil(() => _motor.AcksReceived == 3, Patience));
        Assert.Equal(0L, _motor.ErrorsReceived);
    }

    [Theory]
    [InlineData(double.NaN, 0, "speed")]
    [InlineData(double.PositiveInfinity, 0, "speed")]
    [InlineData(10_000.5, 0, "speed")]
    [InlineData(-10_001, 0, "speed")]
    [InlineData(0, double.NaN, "angle")]
    [InlineData(0, 3.1425, "angle")]
    [InlineData(0, -4, "angle")]
    public void Out_of_range_commands_are_refused_and_nothing_is_sent(double speed, double angle, string param)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => _motor.Command(speed, angle));
        Assert.Equal(param, ex.ParamName);
        Assert.Contains("refused, not clamped", ex.Message, StringComparison.Ordinal);
        Assert.Equal(0L, _motor.FramesSent);
        _motor.Command(10_000, 3.142); // the limits themselves go through
        Assert.True(_sim.WaitUntil(s => s.Frames == 1, Patience));
        Assert.Equal((10_000, 3_142), (_sim.State.Speed, _sim.State.AngleMrad));
    }

    [Fact]
    public void An_out_of_range_write_faults_the_movement_and_the_motor_is_zeroed()
    {
        using var pilot = new SerialPilot { Timeout = TimeSpan.FromSeconds(5) }; // the pilot's watchdog is not under test
        pilot.DObject.AttachOutput(_motor);
        IEnumerable<bool> Runaway()
        {
            pilot.DObject.Set(500, 0);
            yield return true;
            pilot.DObject.Set(50_000, 0); // a bug upstream
            yield return true;
        }

        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => DriveTask.WaitDriveTask(pilot.Bind(Runaway())));
        Assert.Equal("speed", ex.ParamName);
        Assert.True(_sim.WaitUntil(s => s.StopCause == MotorStopCause.Zero, Patience));
        Assert.Equal(0, _sim.State.Speed);
    }

    [Fact]
    public void Dispose_sends_a_zero_and_later_calls_are_refused_or_no_ops()
    {
        _motor.Command(300, 0);
        Assert.True(_sim.WaitUntil(s => s.Speed == 300, Patience));
        _motor.Dispose();
        Assert.True(_sim.WaitUntil(s => s.StopCause == MotorStopCause.Zero, Patience));
        _motor.Zero(); // e.g. a pilot disposed after its controller: the motor was zeroed already
        Assert.Throws<ObjectDisposedException>(() => _motor.Command(1, 0));
        Assert.Throws<ObjectDisposedException>(() => _motor.KeepAlive());
        _motor.Dispose();
    }

    [Fact]
    public void A_T_frame_sets_the_controller_timeout_on_open()
    {
        using var link = new StreamPair();
        using var sim = new SimulatedMotorController(link.Controller);
        using var motor = new SerialMotorController(link.Host, new SerialMotorControllerOptions { ControllerTimeout = TimeSpan.FromMilliseconds(250) });
        Assert.True(sim.WaitUntil(s => s.Timeout == TimeSpan.FromMilliseconds(250), Patience));
    }

    [Fact]
    public void Options_are_checked()
    {
        Assert.Throws<ArgumentOutOfRangeException>(() => new SerialMotorController(Stream.Null, new SerialMotorControllerOptions { WriteTimeout = TimeSpan.Zero }));
        Assert.Throws<ArgumentOutOfRangeException>(() => new SerialMotorController(Stream.Null, new SerialMotorControllerOptions { ControllerTimeout = TimeSpan.FromMilliseconds(5) }));
        Assert.Throws<ArgumentOutOfRangeException>(() => new SerialMotorController(Stream.Null, new SerialMotorControllerOptions { ControllerTimeout = TimeSpan.FromMilliseconds(100.5) }));
        Assert.Throws<ArgumentException>(() => new SerialMotorController(new MemoryStream([], writable: false)));
        var ex = Assert.Throws<IOException>(() => new SerialMotorController("/nonexistent/tty"));
        Assert.Contains("/nonexistent/tty", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void After_a_failed_write_the_next_frame_starts_on_a_fresh_line()
    {
        using var link = new StreamPair();
        using var sim = new SimulatedMotorController(link.Controller, new SimulatedMotorControllerOptions { Timeout = TimeSpan.FromSeconds(10) });
        var cutting = new CuttingStream(link.Host);
        using var motor = new SerialMotorController(cutting, new SerialMotorControllerOptions { ReadReplies = false });
        cutting.CutNext = true;
        Assert.Throws<IOException>(() => motor.Command(700, 0)); // half the line went out
        motor.Command(300, 0);
        Assert.True(sim.WaitUntil(s => s.Frames == 1, Patience));
        SimulatedMotorState st = sim.State;
        Assert.Equal((300, 1L), (st.Speed, st.Errors)); // the cut line was refused, the next one read whole
    }

    /// <summary>Writes half of one write and then fails, as a link that drops mid-frame.</summary>
    private sealed class CuttingStream(Stream inner) : Stream
    {
        public bool CutNext { get; set; }

        public override bool CanRead => false;

        public override bool CanSeek => false;

        public override bool CanWrite => true;

        public override long Length => throw new NotSupportedException();

        public override long Position { get => throw new NotSupportedException(); set => throw new NotSupportedException(); }

        public override void Flush() => inner.Flush();

        public override int Read(byte[] buffer, int offset, int count) => throw new NotSupportedException();

        public override long Seek(long offset, SeekOrigin origin) => throw new NotSupportedException();

        public override void SetLength(long value) => throw new NotSupportedException();

        public override void Write(byte[] buffer, int offset, int count)
        {
            if (CutNext)
            {
                CutNext = false;
                inner.Write(buffer, offset, count / 2);
                throw new IOException("link dropped");
            }

            inner.Write(buffer, offset, count);
        }
    }
}
